"""Devices announced over discovery topics become addressable without code
changes; names resolve case- and separator-insensitively."""

from __future__ import annotations

import json
import time

import pytest

from omniact_iot_mqtt.client import paho
from omniact_iot_mqtt.hub import MqttHub
from omniact_iot_mqtt.settings import parse_url
from omniact_sdk.actions import ResultCode

pytestmark = pytest.mark.mqtt


class RawDevice:
    """A hand-written device on a bare paho client: what a third-party
    firmware does, no simulator code involved."""

    def __init__(self, url: str) -> None:
        mqtt = paho()
        addr = parse_url(url)
        self.client = mqtt.Client(callback_api_version=mqtt.CallbackAPIVersion.VERSION2)
        self.client.connect(addr.host, addr.port)
        self.client.loop_start()

    def publish(self, topic: str, payload, retain: bool = True) -> None:
        data = payload if isinstance(payload, (str, bytes)) else json.dumps(payload)
        self.client.publish(topic, data, qos=1, retain=retain).wait_for_publish(3)

    def close(self) -> None:
        self.client.disconnect()
        self.client.loop_stop()


def test_announced_light_is_addressable_and_removable(broker_url, topics, make_ctx, call, settings_for):
    prefix = topics["discovery_prefix"]
    dev = RawDevice(broker_url)
    try:
        config = {  # Tasmota/ESPHome style: abbreviations, base topic, availability list
            "~": "porch/lamp1", "name": "Porch Lamp", "uniq_id": "porch-lamp-1", "schema": "json",
            "cmd_t": "~/cmd", "stat_t": "~/stat", "brightness": True, "bri_scl": 100,
            "avty": [{"t": "~/lwt", "pl_avail": "up", "pl_not_avail": "down"}],
        }
        dev.publish(f"{prefix}/light/porch/lamp1/config", config)
        dev.publish("porch/lamp1/lwt", "up")

        def echo(_c, _u, msg):
            cmd = json.loads(msg.payload)
            dev.client.publish("porch/lamp1/stat", json.dumps({"state": cmd["state"], "brightness": cmd.get("brightness", 100)}))

        dev.client.message_callback_add("porch/lamp1/cmd", echo)
        dev.client.subscribe("porch/lamp1/cmd")
        time.sleep(0.1)
        ctx = make_ctx(settings_for(broker_url, topics))
        r = call(ctx, "control_light", device="PORCH lamp", action="on", brightness=30)
        assert r.code is ResultCode.OK, r.message
        assert r.data["observed"] == {"state": "ON", "brightness": 30}

        hub = MqttHub.from_context(ctx)
        dev.publish(f"{prefix}/light/porch/lamp1/config", b"")  # removal
        deadline = time.monotonic() + 3
        while hub.devices("light") and time.monotonic() < deadline:
            time.sleep(0.01)
        assert call(ctx, "control_light", device="porch lamp", action="on").code is ResultCode.NOT_FOUND
    finally:
        dev.close()


def test_unsupported_announcements_are_reported_not_fatal(broker_url, topics, make_ctx, call, settings_for):
    prefix = topics["discovery_prefix"]
    dev = RawDevice(broker_url)
    try:
        dev.publish(f"{prefix}/light/old/config", {"name": "Old Lamp", "cmd_t": "old/set", "schema": "basic"})
        dev.publish(f"{prefix}/select/bad/config", b"{not json")
        ctx = make_ctx(settings_for(broker_url, topics))
        hub = MqttHub.from_context(ctx)
        assert hub.ready(3) is None
        assert "'basic' is not one of Home Assistant's" in hub.rejected[f"{prefix}/light/old/config"]
        assert "not JSON" in hub.rejected[f"{prefix}/select/bad/config"]
        assert call(ctx, "control_light", device="old lamp", action="on").code is ResultCode.NOT_FOUND
    finally:
        for t in ("light/old", "select/bad"):
            dev.publish(f"{prefix}/{t}/config", b"")
        dev.close()


def test_default_home_is_discovered_with_planner_names(ctx):
    hub = MqttHub.from_context(ctx)
    assert hub.ready(3) is None
    names = {d.name: d.kind for d in hub.devices()}
    assert names == {
        "Living Room Light": "light", "Entrance Light": "light", "Reading Desk Light": "light",
        "Air Conditioner": "climate", "Audio Player": "audio", "Home Mode": "select",
        "Water Heater Target Temperature": "select",
    }
    climate = hub.devices("climate")[0].describe()
    assert climate["min_temp"] == 16 and "cool" in climate["modes"]
    d = hub.directory
    assert d.resolve("light", "living_room-LIGHT").name == "Living Room Light"
    assert d.resolve("select", "water heater").name == "Water Heater Target Temperature"
    with pytest.raises(LookupError, match="several"):
        d.resolve("light", "light")
