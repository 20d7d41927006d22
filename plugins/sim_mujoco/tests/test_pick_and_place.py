"""Scripted pick-and-place from randomized initial poses: every object class
succeeds in at least 95 % of unperturbed seeded trials (the oracle judges)."""

from __future__ import annotations

from typing import Any

import pytest

pytestmark = pytest.mark.sim

CLASSES = ("pillbox", "bowl", "bottle", "sponge", "cup", "book")
SEEDS = range(20)
DISTRACTOR = {"pillbox": "cup", "bowl": "sponge", "bottle": "pillbox", "sponge": "bowl", "cup": "pillbox",
              "book": "pillbox"}


def trial_plan(kind: str, seed: int) -> tuple[list[tuple[str, str, str]], str, str]:
    """Layout, source and target of one trial: sources and targets rotate with the seed."""
    source = ("tray", "table", "basket")[seed % 3]
    target = {"tray": ("basket", "table"), "table": ("basket", "tray"), "basket": ("tray", "table")}[source][seed % 2]
    layout = [(kind, kind, source), ("distractor", DISTRACTOR[kind], source)]
    return layout, source, target


def run_trial(kind: str, seed: int) -> tuple[bool, str]:
    from omniact_sim_mujoco.drivers import SimArm, SimGripper
    from omniact_sim_mujoco.expert import PickAndPlaceRun
    from omniact_sim_mujoco.scene import tabletop_scene
    from omniact_sim_mujoco.world import SimWorld

    layout, source, target = trial_plan(kind, seed)
    with SimWorld(tabletop_scene(seed, layout), seed=seed) as world:
        arm, gripper = SimArm(world=world), SimGripper(world=world)
        for d in (arm, gripper):
            d.configure()
            d.activate()
        result = PickAndPlaceRun(world, arm, gripper, kind, source, target).run()
        world.settle(0.5)
        truth = world.oracle()
        ok = result.ok and truth.objects[kind].location == target and truth.gripper.holding is None
        return ok, f"seed {seed} {source}->{target}: {result.code.value} {result.message}; oracle {truth.objects[kind].location}"


@pytest.mark.parametrize("kind", CLASSES)
def test_success_rate_per_class(kind: str) -> None:
    outcomes = [run_trial(kind, s) for s in SEEDS]
    failures = [msg for ok, msg in outcomes if not ok]
    rate = 1 - len(failures) / len(outcomes)
    assert rate >= 0.95, f"{kind}: {rate:.0%} success over {len(outcomes)} seeds; failures: {failures}"


def test_reported_success_agrees_with_oracle(rig: Any) -> None:
    from omniact_sim_mujoco.expert import PickAndPlaceRun

    world, arm, gripper = rig
    during: dict[str, str] = {}
    world.phase_listeners.append(lambda phase, t: during.setdefault(phase, world.oracle().location("bottle")))
    result = PickAndPlaceRun(world, arm, gripper, "water", "tray", "basket").run()
    assert result.ok, result.message
    assert during["grasp"] == "tray" and during["carry"] == "held" and during["retreat"] == "basket"
    assert result.data["item"] == "bottle"  # the paper's "water" is the bottle
    world.settle(0.5)
    assert world.oracle().objects["bottle"].location == "basket"


def test_unknown_names_are_not_found(rig: Any) -> None:
    from omniact_sim_mujoco.expert import PickAndPlaceRun

    world, arm, gripper = rig
    r = PickAndPlaceRun(world, arm, gripper, "elephant", "tray", "basket").run()
    assert r.code.value == "NOT_FOUND" and "objects:" in r.message
    r = PickAndPlaceRun(world, arm, gripper, "pillbox", "fridge", "basket").run()
    assert r.code.value == "NOT_FOUND" and "tray" in r.message
    r = PickAndPlaceRun(world, arm, gripper, "pillbox", "basket", "tray").run()
    assert r.code.value == "NOT_FOUND" and "not found on the basket" in r.message
