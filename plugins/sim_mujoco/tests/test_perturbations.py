"""Each perturbation produces the failure it names (the oracle says so) and
frames that differ visibly from the unperturbed run of the same seed."""

from __future__ import annotations

from typing import Any, Callable

import pytest

pytestmark = pytest.mark.sim

# Mean absolute pixel difference (0-255) that counts as visible; re-rendering
# an unchanged scene gives exactly 0.
VISIBLE = 1.0


def pick(make_world: Callable[..., Any], *perturbations: Any, item: str = "pillbox") -> Any:
    from omniact_sim_mujoco.episodes import run_pick_episode

    return run_pick_episode(make_world("tabletop", 0), item, "tray", "basket", perturbations=perturbations)


@pytest.fixture
def nominal(make_world: Callable[..., Any]) -> Any:
    ep = pick(make_world)
    assert ep.result.ok and ep.oracle.location("pillbox") == "basket"
    return ep


def visible_change(ep: Any, nominal: Any, camera: str) -> float:
    from omniact_sim_mujoco.episodes import mean_abs_diff

    return mean_abs_diff(ep.final.images[camera], nominal.final.images[camera])


def onset(ep: Any, kind: str) -> Any:
    events = [e for e in ep.oracle.perturbations if e.kind == kind]
    assert len(events) == 1, ep.oracle.perturbations
    return events[0]


def test_remove_object_during_carry(make_world: Callable[..., Any], nominal: Any) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    ep = pick(make_world, Perturbation(kind="remove_object"))
    assert ep.result.code.value == "FAILED" and "lost" in ep.result.message
    assert ep.oracle.location("pillbox") == "removed"
    assert ep.oracle.gripper.holding is None
    ev = onset(ep, "remove_object")
    assert ev.trigger == "phase:carry" and ev.sim_time == pytest.approx(ep.frame("carry").sim_time)
    assert visible_change(ep, nominal, "front") > VISIBLE


def test_slip_after_lift(make_world: Callable[..., Any], nominal: Any) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    ep = pick(make_world, Perturbation(kind="slip_after_lift"))
    assert ep.result.code.value == "FAILED"
    truth = ep.oracle
    # Physics let it fall: it is back down (in the tray it was lifted from), not in the basket, not held.
    assert truth.location("pillbox") not in ("basket", "held", "removed")
    assert truth.objects["pillbox"].position[2] < 0.05
    assert truth.gripper.holding is None
    assert onset(ep, "slip_after_lift").sim_time > ep.frame("lift").sim_time
    assert visible_change(ep, nominal, "front") > VISIBLE


def test_displace_before_grasp(make_world: Callable[..., Any], nominal: Any) -> None:
    import math

    from omniact_sim_mujoco.perturb import Perturbation

    ep = pick(make_world, Perturbation(kind="displace_before_grasp", magnitude=0.07))
    assert ep.result.code.value == "FAILED" and "grasp failed" in ep.result.message
    start = nominal.oracle  # same seed: where it would have been
    truth = ep.oracle
    assert truth.location("pillbox") == "tray" and truth.gripper.holding is None
    moved = math.dist(truth.objects["pillbox"].position[:2], _initial(make_world, "pillbox")[:2])
    assert moved > 0.05
    assert start.location("pillbox") == "basket"
    assert visible_change(ep, nominal, "front") > VISIBLE


def _initial(make_world: Callable[..., Any], name: str) -> tuple[float, ...]:
    return make_world("tabletop", 0).oracle().objects[name].position


def test_missing_at_start(make_world: Callable[..., Any], nominal: Any) -> None:
    from omniact_sim_mujoco.episodes import mean_abs_diff
    from omniact_sim_mujoco.perturb import Perturbation

    ep = pick(make_world, Perturbation(kind="missing_at_start", target="pillbox"))
    assert ep.result.code.value == "NOT_FOUND" and "not found on the tray" in ep.result.message
    assert ep.oracle.location("pillbox") == "removed"
    assert onset(ep, "missing_at_start").trigger == "now"
    # The tray is visibly emptier than in the unperturbed start frame.
    assert mean_abs_diff(ep.frame("start").images["front"], nominal.frame("start").images["front"]) > 0.1
    assert visible_change(ep, nominal, "front") > VISIBLE


def test_block_corridor(make_world: Callable[..., Any]) -> None:
    from omniact_sim_mujoco.episodes import run_navigation_episode
    from omniact_sim_mujoco.perturb import Perturbation

    free = run_navigation_episode(make_world("home", 0), "entrance")
    assert free.result.ok and free.oracle.base.place == "entrance"
    ep = run_navigation_episode(make_world("home", 0), "entrance",
                                perturbations=[Perturbation(kind="block_corridor", delay=1.0)])
    assert ep.result.code.value == "FAILED" and "blocked" in ep.result.message
    assert ep.oracle.base.place != "entrance" and ep.oracle.base.room == "living_room"
    ev = onset(ep, "block_corridor")
    assert ev.target == "entrance_door" and ev.sim_time == pytest.approx(ep.frame("navigate").sim_time + 1.0, abs=0.02)
    assert visible_change(ep, free, "base_camera") > VISIBLE


def test_camera_noise_hits_only_its_camera(tabletop: Any) -> None:
    from omniact_sim_mujoco.episodes import mean_abs_diff
    from omniact_sim_mujoco.perturb import Perturbation

    before = {c: tabletop.render(c) for c in ("front", "side")}
    assert mean_abs_diff(before["front"], tabletop.render("front")) == 0.0  # rendering is deterministic
    tabletop.perturbations.schedule(Perturbation(kind="camera_noise", target="front", magnitude=20))
    assert mean_abs_diff(before["front"], tabletop.render("front")) > 5.0
    assert mean_abs_diff(before["side"], tabletop.render("side")) == 0.0
    assert tabletop.oracle().perturbations[0].kind == "camera_noise"


def test_lighting_change_darkens_frames(home: Any) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    before = home.render("base_camera").mean()
    home.perturbations.schedule(Perturbation(kind="lighting_change", magnitude=0.3))
    after = home.render("base_camera").mean()
    assert after < before - 20


def test_perturbation_at_a_sim_time(tabletop: Any) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    t = tabletop.time + 0.25
    tabletop.perturbations.schedule(Perturbation(kind="remove_object", target="cup", at_time=t))
    tabletop.run_for(0.2)
    assert tabletop.oracle().location("cup") == "table"
    tabletop.run_for(0.1)
    truth = tabletop.oracle()
    assert truth.location("cup") == "removed"
    assert truth.perturbations[0].sim_time == pytest.approx(t, abs=tabletop.control_dt)


def test_bad_targets_are_explained(tabletop: Any) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    with pytest.raises(LookupError, match="objects:"):
        tabletop.perturbations.schedule(Perturbation(kind="missing_at_start", target="unicorn"))
    with pytest.raises(LookupError, match="home scene"):
        tabletop.perturbations.schedule(Perturbation(kind="block_corridor", at_time=0.0))
        tabletop.run_for(0.02)
