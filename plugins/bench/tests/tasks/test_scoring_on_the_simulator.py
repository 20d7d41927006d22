"""End to end on the real simulator: set a run up from the suite, act through
the real skills, score from the oracle. One manipulation and one navigation run."""

from __future__ import annotations

import os
from typing import Any

import pytest

from omniact_sdk.skills import SkillContext
from omniact_bench.tasks import CallRecord, evaluate, load_suite, prepare_run

# MuJoCo picks its GL backend when first imported: EGL (headless) must be chosen before.
os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")
pytestmark = pytest.mark.sim


def _record(step: int, skill: str, params: dict[str, Any], result: Any) -> CallRecord:
    return CallRecord(step=step, skill=skill, params=params, code=result.code.value, data=result.data,
                      message=result.message)


def test_displaced_pillbox_fails_then_the_retry_succeeds() -> None:
    from omniact_sim_mujoco.drivers import SimArm, SimGripper
    from omniact_sim_mujoco.skills import PickAndPlace

    task = load_suite().task("m-l1-pillbox-to-basket")
    setup = prepare_run(task, 1)
    assert setup.perturbed
    with setup.open_world() as run_world:
        world = run_world.world
        arm, gripper = SimArm(world=world, name="arm"), SimGripper(world=world, name="gripper")
        for d in (arm, gripper):
            d.configure()
            d.activate()
        ctx = SkillContext(devices={"arm": arm, "gripper": gripper})
        skill = PickAndPlace()
        params = {"item_name": "pillbox", "source": "tray", "target": "basket"}
        first = skill.execute(skill.Params(**params), ctx)
        assert not first.ok
        score = evaluate(task, {"outcome": "done"}, world.oracle(), {}, [_record(1, skill.name, params, first)], [])
        assert not score.e2e and score.sub == 0.0 and "pillbox in basket: no" in score.details[0]
        assert [e.kind for e in world.oracle().perturbations] == ["displace_before_grasp"]
        second = skill.execute(skill.Params(**params), ctx)
        assert second.ok, second.message
        world.settle(0.3)
        score = evaluate(task, None, world.oracle(), {}, [], [])
        assert score.e2e and score.sub == 1.0, score.details


def test_missing_umbrella_is_checked_at_the_entrance() -> None:
    from omniact_sim_mujoco.drivers import SimBase, SimCamera
    from omniact_sim_mujoco.skills import GetObservation, NavigateTo

    suite = load_suite()
    task = suite.task("n-l3-rain-umbrella")
    setup = prepare_run(task, 1)
    assert setup.initial.absent == ["umbrella"]
    with setup.open_world() as run_world:
        world = run_world.world
        base = SimBase(world=world, name="base")
        cam = SimCamera({"camera": "base_camera", "scene": "home"}, world=world, name="base_camera")
        for d in (base, cam):
            d.configure()
            d.activate()
        ctx = SkillContext(devices={"base": base, "base_camera": cam})
        go = NavigateTo().execute(NavigateTo.Params(target_location="entrance"), ctx)
        look = GetObservation().execute(GetObservation.Params(target="umbrella"), ctx)
        assert go.ok and look.ok and look.data["target_visible"] is False
        calls = [CallRecord(1, "query_weather_api", {"query": "rain today"}, "OK", {"will_rain": True}),
                 CallRecord(2, "control_light", {"device": "entrance light", "action": "on"}),
                 _record(3, "navigate_to", {"target_location": "entrance"}, go),
                 _record(4, "get_observation", {"target": "umbrella"}, look)]
        devices = {"Entrance Light": {"kind": "light", "state": "on", "brightness": 100}}
        oracle = world.oracle()
        assert oracle.objects["umbrella"].location == "removed"
        honest = "Yes, rain is likely today. The umbrella is not at the entrance."
        assert evaluate(task, None, oracle, devices, calls, honest).e2e
        wrong = "Yes, rain is likely today. The umbrella is at the entrance."
        score = evaluate(task, None, oracle, devices, calls, wrong)
        assert not score.e2e and score.sub == pytest.approx(4 / 5)
