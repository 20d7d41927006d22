"""Turning a task's run into scene, perturbations and device states."""

from __future__ import annotations

from typing import Any

import pytest

from omniact_bench.tasks import Task, prepare_run, snapshot_devices
from omniact_bench.tasks.setup import apply_device_states, find_simulator

sim = pytest.importorskip("omniact_sim_mujoco")
iot = pytest.importorskip("omniact_iot_mqtt")


def _task(**kw: Any) -> Task:
    base = {"id": "t", "platform": "navigation", "level": "L2", "request": "r",
            "subtasks": [{"name": "s", "check": [{"type": "base_at", "place": "kitchen"}]}]}
    return Task.model_validate({**base, **kw})


def test_run_overrides_merge_onto_the_task() -> None:
    t = _task(initial={"devices": {"entrance light": {"state": "off", "brightness": 50}}, "placements": {"cup": "dining_table"}},
              runs=[{"seed": 0},
                    {"seed": 4, "initial": {"devices": {"entrance light": {"state": "on"}}, "absent": ["umbrella"],
                                            "base_start": "sofa"},
                     "inject": [{"kind": "lighting_change", "magnitude": 0.5},
                                {"kind": "device_fault", "device": "entrance light", "fault": "ignore"}]}])
    r0, r1 = prepare_run(t, 0), prepare_run(t, 1)
    assert not r0.perturbed and r1.perturbed and r1.seed == 4
    assert r1.initial.devices == {"entrance light": {"state": "on", "brightness": 50}}
    assert r1.initial.placements == {"cup": "dining_table"} and r1.initial.base_start == "sofa"
    assert [p.kind for p in r1.perturbations] == ["lighting_change"] and r1.device_faults[0].fault == "ignore"
    assert r1.initial.absent == ["umbrella"]  # the simulator takes it out when it opens the world
    with pytest.raises(IndexError, match="has 2 run"):
        prepare_run(t, 2)


def test_the_simulator_comes_from_a_plugin_and_knows_the_suite_kinds() -> None:
    sim = find_simulator()
    assert {"lighting_change", "missing_at_start", "remove_object"} <= set(sim.perturbation_kinds)
    assert set(sim.platforms) == {"manipulation", "navigation"}
    with pytest.raises(LookupError, match="no simulator 'gazebo'"):
        find_simulator("gazebo")


def test_device_states_round_trip_through_the_simulators() -> None:
    from omniact_iot_mqtt.simulators import default_devices

    devices = default_devices()
    apply_device_states(devices, {
        "reading desk light": {"state": "on", "brightness": 60},  # a Zigbee2MQTT light: scale 254
        "living room light": {"state": "off"},
        "air conditioner": {"power": "on", "temperature": 22},
        "water heater": {"option": "60°C"},
        "audio player": {"state": "playing", "audio_type": "music", "volume": 30},
    })
    snap = snapshot_devices(devices)
    assert snap["Reading Desk Light"] == {"kind": "light", "state": "on", "brightness": 60}
    assert snap["Living Room Light"]["state"] == "off"
    assert snap["Air Conditioner"]["power"] == "on" and snap["Air Conditioner"]["temperature"] == 22
    assert snap["Water Heater"]["option"] == "60°C" and snap["Home Mode"]["option"] == "home"
    assert snap["Audio Player"]["state"] == "playing" and snap["Audio Player"]["volume"] == 30
    with pytest.raises(ValueError, match="not an option"):
        apply_device_states(devices, {"water heater": {"option": "99°C"}})
    with pytest.raises(ValueError, match="not an attribute"):
        apply_device_states(devices, {"entrance light": {"colour": "red"}})
    with pytest.raises(KeyError, match="no simulated device 'garage door'"):
        apply_device_states(devices, {"garage door": {"state": "on"}})


def test_device_faults_are_armed_on_the_home() -> None:
    from omniact_iot_mqtt.simulators import SimulatedHome

    t = _task(runs=[{"seed": 0, "inject": [{"kind": "device_fault", "device": "water heater", "fault": "corrupt",
                                            "times": 2}]}])
    setup = prepare_run(t, 0)
    home = SimulatedHome("mqtt://127.0.0.1:1", devices=setup.devices())  # not started: no connection
    setup.inject_faults(home)
    heater = home["water heater"]
    assert heater._take_fault() == "corrupt" and heater._take_fault() == "corrupt" and heater._take_fault() is None
