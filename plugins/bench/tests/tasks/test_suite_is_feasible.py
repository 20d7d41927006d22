"""Every run of the shipped suite can be done in the simulator: a scripted
expert does the physical sub-tasks through the real skills (retrying a failed
pick twice, as a closed loop would) and the oracle must then agree, and every
observation must see exactly what the oracle says is there. Guards the suite
against simulator changes that would make a task impossible."""

from __future__ import annotations

import os
from typing import Any

import pytest

from omniact_sdk.skills import SkillContext
from omniact_bench.tasks import CallRecord, Task, evaluate, load_suite, prepare_run
from omniact_bench.tasks.schema import BaseAt, CallMade, ObjectAt, SpokenPresence

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is first imported
pytest.importorskip("mujoco")
pytestmark = [pytest.mark.sim, pytest.mark.slow]

SUITE = load_suite()


def _physical_only(task: Task) -> Task | None:
    keep = [p.model_dump() for s in task.subtasks for p in s.check if isinstance(p, (ObjectAt, BaseAt))]
    keep += [p.model_dump() for p in task.success if isinstance(p, (ObjectAt, BaseAt))]
    if not keep:
        return None
    return Task.model_validate({"id": task.id, "platform": task.platform, "level": task.level, "request": "-",
                                "subtasks": [{"name": "physical", "check": keep}], "runs": [{"seed": 0}]})


def _manipulate(task: Task, world: Any, ctx: SkillContext) -> list[CallRecord]:
    from omniact_sim_mujoco.skills import PickAndPlace
    from omniact_sim_mujoco.tabletop import container_of

    skill, out = PickAndPlace(), []
    for sub in task.subtasks:
        for p in sub.check:
            if not isinstance(p, ObjectAt) or p.negate:
                continue
            names = [o.name for o in world.scene.objects if p.object in (o.name, o.kind)]
            for name in names:
                params = {"item_name": name, "source": container_of(world, name), "target": p.at[0]}
                for _ in range(3):
                    r = skill.execute(skill.Params(**params), ctx)
                    out.append(CallRecord(len(out) + 1, skill.name, params, r.code.value, r.data, r.message))
                    if r.ok:
                        break
    return out


def _navigate(task: Task, ctx: SkillContext) -> list[CallRecord]:
    from omniact_sim_mujoco.skills import GetObservation, NavigateTo

    skills = {"navigate_to": NavigateTo(), "get_observation": GetObservation()}
    out = []
    for p in task.predicates:
        if isinstance(p, CallMade) and p.skill in skills:
            sk = skills[p.skill]
            params = {k: v for k, v in p.params.items() if k in sk.Params.model_fields}
            r = sk.execute(sk.Params(**params), ctx)
            out.append(CallRecord(len(out) + 1, sk.name, params, r.code.value, r.data, r.message))
    return out


@pytest.mark.parametrize("task_id", [t.id for t in SUITE.tasks if any(
    isinstance(p, (ObjectAt, BaseAt)) or (isinstance(p, CallMade) and p.skill == "navigate_to") for p in t.predicates)])
def test_every_run_is_feasible(task_id: str) -> None:
    from omniact_sim_mujoco.drivers import SimArm, SimBase, SimCamera, SimGripper

    task = SUITE.task(task_id)
    for i in range(len(task.runs)):
        setup = prepare_run(task, i)
        with setup.open_world() as run_world:
            world = run_world.world
            if world.kind == "tabletop":
                devices = {"arm": SimArm(world=world, name="arm"), "gripper": SimGripper(world=world, name="gripper")}
            else:
                devices = {"base": SimBase(world=world, name="base"),
                           "cam": SimCamera({"camera": "base_camera", "scene": "home"}, world=world, name="cam")}
            for d in devices.values():
                d.configure()
                d.activate()
            ctx = SkillContext(devices=devices)
            calls = _manipulate(task, world, ctx) if world.kind == "tabletop" else _navigate(task, ctx)
            world.settle(0.3)
            oracle = world.oracle()
            assert all(c.code == "OK" for c in calls if c.skill != "pick_and_place"), (task_id, i, calls)
            physical = _physical_only(task)
            if physical is not None:
                score = evaluate(physical, None, oracle, {}, calls, [])
                assert score.e2e, f"{task_id} run {i}: {score.details}"
            for p in task.predicates:
                if isinstance(p, SpokenPresence):
                    truth = all(o.location in p.at for n, o in oracle.objects.items() if p.object in (n, o.kind))
                    looks = [c for c in calls if c.skill == "get_observation"]
                    for c in looks:
                        assert c.data.get("target_visible") is truth, f"{task_id} run {i}: sees {c.data}, truth {truth}"
