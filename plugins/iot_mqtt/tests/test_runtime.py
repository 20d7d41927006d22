"""Deployment start-up through the ``iot_mqtt.runtime`` hook: the simulated
home starts on a real Mosquitto, its devices become planner names, skills use
the shared hub, and everything stops with the runtime."""

from __future__ import annotations

import pytest

from omniact_sdk.actions import ResultCode
from omniact_sdk.config import parse_deployment
from omniact_sdk.runtime import Runtime

pytestmark = pytest.mark.mqtt


def test_runtime_starts_simulated_home_and_skills_use_it(broker_url, topics, make_plugin_host):
    settings = {"mqtt": {"url": broker_url, "simulate_devices": True, **_topic_settings(topics)}}
    host = make_plugin_host("iot_mqtt.*")
    with Runtime(parse_deployment({"settings": settings}), host=host) as rt:
        names = " ".join(rt.world_names()["devices"])
        assert "entrance light" in names and "water heater" in names
        [call] = rt.registry.validate_step({"next_step": {"action": "control_light", "parameters": {
            "device": "entrance light", "action": "on", "brightness": 80}}}).calls
        result = call.skill.execute(call.params, rt.context())
        assert result.code is ResultCode.OK, result.message
        home = rt.resources["iot_mqtt.simulated_home"]
        assert home["entrance_light"].state == {"state": "ON", "brightness": 204, "color_mode": "brightness"}  # 80 % of 255
    assert rt.resources == {}


def test_no_mqtt_settings_means_no_connection(make_plugin_host):
    with Runtime(parse_deployment({}), host=make_plugin_host("iot_mqtt.*")) as rt:
        assert "iot_mqtt.client" not in rt.resources


def _topic_settings(topics):
    return {k: v for k, v in topics.items() if k in ("discovery_prefix", "zigbee2mqtt_base_topic")}
