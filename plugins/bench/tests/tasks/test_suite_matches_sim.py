"""Every name the shipped suite uses exists in the default scenes, device set and
skill registry, so the suite cannot drift from the simulator. Scene descriptions
are data: nothing here starts MuJoCo or a broker."""

from __future__ import annotations

from typing import Any

import pytest

from omniact_bench.tasks import load_suite, prepare_run, snapshot_devices
from omniact_bench.tasks.records import norm
from omniact_bench.tasks.schema import BaseAt, CallMade, DeviceState, ObjectAt, SimPerturbation, SpokenPresence
from omniact_bench.tasks.setup import find_simulator

pytest.importorskip("omniact_sim_mujoco")
pytest.importorskip("omniact_iot_mqtt")

ORACLE_WORDS = {"held", "floor", "removed"}


@pytest.fixture(scope="module")
def suite():  # type: ignore[no-untyped-def]
    return load_suite()


def _where_names(scene: Any) -> set[str]:
    if scene.name == "tabletop" or hasattr(scene, "containers"):
        return {c.name for c in scene.containers} | ORACLE_WORDS
    return {f.name for f in scene.furniture} | ORACLE_WORDS


def _has_object(scene: Any, name: str) -> bool:
    key = name.replace(" ", "_")
    return any(key in (o.name, o.kind, o.kind + "s") for o in scene.objects)


def test_objects_containers_and_places_exist(suite) -> None:  # type: ignore[no-untyped-def]
    from omniact_sim_mujoco.simulator import build_scene

    for task in suite.tasks:
        for i in range(len(task.runs)):
            setup = prepare_run(task, i)
            kind = find_simulator().platforms[task.platform]
            scene = build_scene(kind, setup.seed, setup.initial.model_dump())  # validates the layout / placements
            where = _where_names(scene)
            for p in task.predicates:
                if isinstance(p, (ObjectAt, SpokenPresence)):
                    assert _has_object(scene, p.object), f"{task.id} run {i}: no object {p.object!r}"
                    assert set(p.at) <= where, f"{task.id}: {set(p.at) - where} not in the {kind} scene"
                if task.platform == "navigation" and isinstance(p, BaseAt):
                    scene.place(p.place)
                if isinstance(p, CallMade) and p.skill == "navigate_to":
                    for key in ("target_location",):
                        if key in p.params:
                            scene.place(str(p.params[key]).replace(" ", "_"))
            for inj in setup.perturbations:
                assert inj.kind in find_simulator().perturbation_kinds
                if inj.target and inj.kind not in ("camera_noise", "block_corridor", "lighting_change"):
                    assert _has_object(scene, inj.target), f"{task.id}: perturbation target {inj.target!r}"
            for name in setup.initial.absent:
                assert _has_object(scene, name), f"{task.id}: absent {name!r}"
            if task.platform == "navigation":
                assert scene.base_start in {pl.name for pl in scene.places}


def test_devices_and_attributes_exist(suite) -> None:  # type: ignore[no-untyped-def]
    from omniact_bench.tasks.evaluate import find_device

    for task in suite.tasks:
        for i in range(len(task.runs)):
            setup = prepare_run(task, i)
            devices = setup.devices()  # applies the initial states (raises on a bad one)
            states = {norm(k): v for k, v in snapshot_devices(devices).items()}
            for p in task.predicates:
                if isinstance(p, DeviceState):
                    key = find_device(states, p.device)
                    assert key is not None, f"{task.id}: no device {p.device!r}"
                    assert p.attribute in states[key], f"{task.id}: {p.device} has no {p.attribute!r}"
            for name, wanted in setup.initial.devices.items():
                key = find_device(states, name)
                assert key is not None
                for attr, value in wanted.items():
                    assert states[key][attr] == value or norm(states[key][attr]) == norm(value), (task.id, attr)
            for f in setup.device_faults:
                assert find_device(states, f.device) is not None, f"{task.id}: fault on unknown {f.device!r}"


def test_skills_and_parameters_exist(suite) -> None:  # type: ignore[no-untyped-def]
    from omniact_sdk.plugins import PluginHost

    registry = PluginHost().skills()
    for task in suite.tasks:
        for p in task.predicates:
            if isinstance(p, CallMade):
                skill = registry.find(p.skill)
                assert skill is not None, f"{task.id}: no skill {p.skill!r}"
                fields = set(skill.Params.model_fields)
                assert set(p.params) <= fields, f"{task.id}: {p.skill} has no {set(p.params) - fields}"


def test_perturbation_fields_follow_the_simulator() -> None:
    from typing import get_args

    from omniact_sim_mujoco.perturb import Perturbation

    assert set(SimPerturbation.model_fields) == set(Perturbation.model_fields)
    assert set(get_args(Perturbation.model_fields["kind"].annotation)) == set(find_simulator().perturbation_kinds)


def test_world_names_match_the_scenes_and_devices(suite) -> None:  # type: ignore[no-untyped-def]
    from omniact_iot_mqtt.simulators import default_devices
    from omniact_sim_mujoco.scene import home_scene, tabletop_scene

    home, desk = home_scene(0), tabletop_scene(0)
    assert suite.world is not None
    canon = [e.split("|")[0] for e in suite.world.places]
    assert {c.replace(" ", "_") for c in canon} == {p.name for p in home.places}
    devices = {norm(d.name) for d in default_devices()}
    for entry in suite.world.devices:
        name = norm(entry.split("|")[0])
        assert any(set(name.split()) <= set(d.split()) for d in devices), f"world device {name!r}"
    for entry in suite.world.objects:
        assert any(_has_object(s, n) for s in (desk, home) for n in entry.split("|")), entry
