"""Each supported device format, from a fixture recorded from the project's
published examples (tests/fixtures), announced on a real Mosquitto and
answered by firmware written to the protocol (tests/firmware.py); the skills
drive it end to end. docs/iot_mqtt.md lists each format with its test here."""

from __future__ import annotations

import json
import time
from typing import Any, Callable, Iterator

import pytest

from omniact_iot_mqtt.hub import MqttHub
from omniact_sdk.actions import ResultCode

from iot_mqtt_firmware import (Firmware, HaSwitch, JsonLight, OfficeRgbLight, ShellyBulb, StudyAc, Tasmota, Zigbee2Mqtt,
                      announce, load_fixture)

pytestmark = pytest.mark.mqtt


@pytest.fixture
def firmware(broker_url: str) -> Iterator[Callable[..., Firmware]]:
    made: list[Firmware] = []

    def make(**kwargs: Any) -> Firmware:
        fw = Firmware(broker_url, **kwargs)
        made.append(fw)
        return fw

    yield make
    for fw in made:
        fw.close()


@pytest.fixture
def agent(broker_url, topics, make_ctx, settings_for):
    """The agent's context, created after the devices announced (retained)."""
    return lambda **extra: make_ctx(settings_for(broker_url, topics, **extra))


def configs(fixture: dict[str, Any]) -> list[dict[str, Any]]:
    return [c["payload"] for c in fixture["configs"]]


# -- Home Assistant ------------------------------------------------------------

def test_ha_switch_docs_examples_full_and_abbreviated(firmware, topics, agent, call):
    fix = load_fixture("ha_switch_irrigation.json", topics)
    fw = firmware()
    plugs = [HaSwitch(fw, cfg) for cfg in configs(fix)]
    announce(fw, fix)
    fw.sync()
    ctx = agent()
    r = call(ctx, "control_switch", device="garden", action="on")
    assert r.code is ResultCode.OK, r.message
    assert (plugs[0].state, plugs[1].state) == ("ON", "OFF")
    r = call(ctx, "control_switch", device="garden abbreviated", action="toggle")
    assert r.code is ResultCode.OK and plugs[1].state == "ON" and r.data["observed"] == {"state": "ON"}
    assert call(ctx, "control_switch", device="garden", action="off").code is ResultCode.OK
    assert plugs[0].state == "OFF"


def test_ha_json_light_docs_example(firmware, topics, agent, call):
    fix = load_fixture("ha_light_json_kitchen.json", topics)
    fw = firmware()
    cfg = configs(fix)[0]
    light = JsonLight(fw, cfg["~"] + "/set", cfg["~"] + "/state")
    announce(fw, fix)
    fw.sync()
    r = call(agent(), "control_light", device="kitchen", action="on", brightness=50)
    assert r.code is ResultCode.OK, r.message
    assert light.state == {"state": "ON", "brightness": 128}


def test_ha_default_schema_light_topics_per_attribute(firmware, topics, agent, call):
    fix = load_fixture("ha_light_default_office_rgb.json", topics)
    fw = firmware()
    light = OfficeRgbLight(fw, configs(fix)[0])
    announce(fw, fix)
    fw.sync()
    r = call(agent(), "control_light", device="office light rgb", action="on", brightness=40, color="red")
    assert r.code is ResultCode.OK, r.message
    assert light.state == {"state": "ON", "brightness": 102, "rgb": [255, 0, 0]}
    sent = [t.rsplit("/", 2)[-2] for t, _ in fw.commands]
    assert sent == ["brightness", "rgb", "light"]  # on_command_type "last": styles first, then payload_on
    assert r.data["observed"]["color"] == "255,0,0"  # through the published rgb_value_template
    r = call(agent(), "control_light", device="office light rgb", action="off")
    assert r.code is ResultCode.OK and light.state["state"] == "OFF"


def test_ha_template_schema_light_shelly_example(firmware, topics, agent, call):
    fix = load_fixture("ha_light_template_shelly_bulb.json", topics)
    fw = firmware()
    bulb = ShellyBulb(fw, configs(fix)[0])
    announce(fw, fix)
    fw.sync()
    ctx = agent()
    r = call(ctx, "control_light", device="bulb white", action="on", brightness=50, color_temp=3000)
    assert r.code is ResultCode.OK, r.message
    sent = json.loads(fw.commands[-1][1])  # rendered by the published command_on_template
    assert sent == {"turn": "on", "mode": "white", "brightness": 50.0, "temp": 3003.0}
    assert bulb.status["ison"] and bulb.status["brightness"] == 50
    r = call(ctx, "control_light", device="bulb white", action="off")
    assert r.code is ResultCode.OK and json.loads(fw.commands[-1][1]) == {"turn": "off", "mode": "white"}
    fw.publish(configs(fix)[0]["availability_topic"], "false", retain=True)  # payload_not_available
    hub = MqttHub.from_context(ctx)
    spec = hub.directory.resolve("light", "bulb white")
    deadline = time.monotonic() + 3
    while hub.directory.is_available(spec) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert call(ctx, "control_light", device="bulb white", action="on").code is ResultCode.UNAVAILABLE


def test_ha_climate_power_topic_and_command_templates(firmware, topics, agent, call):
    fix = load_fixture("ha_climate_study.json", topics)
    fw = firmware()
    ac = StudyAc(fw, configs(fix)[0])
    announce(fw, fix)
    fw.sync()
    ctx = agent(air_conditioner="study")
    r = call(ctx, "control_AC", action="cool", temperature=22)
    assert r.code is ResultCode.OK, r.message
    got = {t.rsplit("/", 2)[-2]: p for t, p in fw.commands}
    assert got == {"power": "ON", "mode": "on", "temperature": '{"target": 22.0 }'}  # templates rendered
    assert ac.state == {"mode": "cool", "target": 22, "fan": "low"}
    r = call(ctx, "control_AC", action="off")
    assert r.code is ResultCode.OK and ac.power == "OFF" and ac.state["mode"] == "off"


def test_ha_device_based_discovery_and_its_changes(firmware, topics, agent, call, broker_url):
    fix = load_fixture("ha_device_based.json", topics)
    fw = firmware()
    device = configs(fix)[0]
    kettle = HaSwitch(fw, device["cmps"]["plug"])
    lamp = JsonLight(fw, device["cmps"]["lamp"]["cmd_t"], device["cmps"]["lamp"]["stat_t"])
    announce(fw, fix)
    fw.sync()
    ctx = agent()
    hub = MqttHub.from_context(ctx)
    assert hub.ready(3) is None
    assert {(d.name, d.kind) for d in hub.devices()} == {("Kitchen Kettle", "switch"), ("Kitchen Lamp", "light")}
    assert call(ctx, "control_switch", device="kettle", action="on").code is ResultCode.OK and kettle.state == "ON"
    assert call(ctx, "control_light", device="kitchen lamp", action="on").code is ResultCode.OK
    assert lamp.state["state"] == "ON"

    changed = json.loads(json.dumps(device))
    changed["cmps"]["lamp"] = {"p": "light"}  # Home Assistant: a component reduced to its platform is removed
    fw.publish(fix["configs"][0]["topic"], changed, retain=True)
    deadline = time.monotonic() + 3
    while len(hub.devices()) != 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert [d.name for d in hub.devices()] == ["Kitchen Kettle"]
    assert call(ctx, "control_light", device="kitchen lamp", action="on").code is ResultCode.NOT_FOUND
    fw.publish(fix["configs"][0]["topic"], b"", retain=True)  # removal of the whole device
    deadline = time.monotonic() + 3
    while hub.devices() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert hub.devices() == []


# -- Zigbee2MQTT ---------------------------------------------------------------

def test_z2m_default_settings_no_availability_and_get_reads_state(firmware, topics, agent, call):
    fix = load_fixture("z2m_bridge.json", topics)
    fw = firmware()
    bridge = Zigbee2Mqtt(fw, topics["zigbee2mqtt_base_topic"], fix)  # info_default: availability off
    bridge.state["hallway bulb"].update(state="ON", brightness=127)  # not retained: the agent cannot know
    fw.sync()
    ctx = agent()
    r = call(ctx, "control_light", device="hallway bulb", action="brighten")
    assert r.code is ResultCode.OK, r.message  # not UNAVAILABLE: no availability report is expected
    assert bridge.gets == ["hallway bulb"]  # asked for the state before a relative command
    assert r.data["observed"]["brightness"] == 70  # 50 % + 20, not 0 + 20
    r = call(ctx, "control_light", device="hallway bulb", action="dim")
    assert r.code is ResultCode.OK and bridge.gets == ["hallway bulb"]  # fresh state: no second /get


def test_z2m_availability_from_bridge_info_and_per_device(firmware, topics, agent, call):
    fix = load_fixture("z2m_bridge.json", topics)
    fw = firmware()
    Zigbee2Mqtt(fw, topics["zigbee2mqtt_base_topic"], fix, info="info_availability", offline=("hallway bulb",))
    fw.publish(f"{topics['zigbee2mqtt_base_topic']}/desk plug/availability", b"", retain=True)  # never reported
    fw.sync()
    ctx = agent()
    r = call(ctx, "control_light", device="hallway bulb", action="on")
    assert r.code is ResultCode.UNAVAILABLE and "offline" in r.message
    assert call(ctx, "control_light", device="colour bulb", action="on").code is ResultCode.OK
    # availability is off for the plug in its own device settings: no report needed
    assert call(ctx, "control_switch", device="desk plug", action="on").code is ResultCode.OK


def test_z2m_switches_endpoints_groups_and_colour(firmware, topics, agent, call):
    fix = load_fixture("z2m_bridge.json", topics)
    fw = firmware()
    base = topics["zigbee2mqtt_base_topic"]
    bridge = Zigbee2Mqtt(fw, base, fix)
    fw.sync()
    ctx = agent()
    assert call(ctx, "control_switch", device="desk plug", action="on").code is ResultCode.OK
    assert bridge.state["desk plug"]["state"] == "ON"
    r = call(ctx, "control_switch", device="stairs switch l2", action="on")
    assert r.code is ResultCode.OK, r.message
    assert fw.commands[-1] == (f"{base}/stairs switch/set", '{"state_l2": "ON"}')
    assert bridge.state["stairs switch"] == {"state_l1": "OFF", "state_l2": "ON"}
    r = call(ctx, "control_light", device="downstairs lights", action="on", brightness=30)
    assert r.code is ResultCode.OK, r.message
    assert bridge.state["hallway bulb"]["brightness"] == bridge.state["living/colour bulb"]["brightness"] == 76
    r = call(ctx, "control_light", device="colour bulb", action="on", color="blue")
    assert r.code is ResultCode.OK, r.message
    assert bridge.state["living/colour bulb"]["color_mode"] == "xy"
    r = call(ctx, "control_light", device="hallway bulb", action="on", color_temp=2700)
    assert r.code is ResultCode.OK and bridge.state["hallway bulb"]["color_temp"] == 370
    r = call(ctx, "control_light", device="hallway bulb", action="on", color="red")
    assert r.code is ResultCode.REJECTED and "not a colour light" in r.message
    r = call(ctx, "control_light", device="hallway bulb", action="on", color_temp=6500)  # 154 mired < 250
    assert r.code is ResultCode.REJECTED and "2203-4000 K" in r.message


# -- Tasmota -------------------------------------------------------------------

def test_tasmota_plug_relays_and_rgbcw_bulb(firmware, topics, agent, call):
    fix = load_fixture("tasmota_discovery.json", topics)
    fw = firmware()
    plug, t1, bulb = (Tasmota(fw, cfg) for cfg in configs(fix))
    announce(fw, fix)
    fw.sync()
    ctx = agent()
    hub = MqttHub.from_context(ctx)
    assert hub.ready(3) is None
    assert sorted(d.name for d in hub.devices("switch")) == ["Tasmota", "Tasmota", "Tasmota2", "Tasmota3"]
    r = call(ctx, "control_switch", device="tasmota", action="on")  # both keep Tasmota's default name
    assert r.code is ResultCode.INVALID and "name conflict" in r.message
    r = call(ctx, "control_switch", device="tasmota_F17F56", action="on")  # the plug, by its topic
    assert r.code is ResultCode.OK, r.message
    assert plug.state["POWER"] == "ON" and fw.commands[-1] == ("cmnd/tasmota_F17F56/POWER", "ON")
    assert call(ctx, "control_switch", device="tasmota2", action="on").code is ResultCode.OK
    assert t1.state == {"POWER1": "OFF", "POWER2": "ON", "POWER3": "OFF"}
    r = call(ctx, "control_switch", device="tasmota3", action="toggle")  # asks STATE first
    assert r.code is ResultCode.OK and t1.state["POWER3"] == "ON"
    assert ("cmnd/E8DB8494B051/STATE", "") in fw.commands
    r = call(ctx, "control_light", device="porch bulb", action="on", brightness=40, color="blue")
    assert r.code is ResultCode.OK, r.message
    assert bulb.state["Dimmer"] == 40 and bulb.state["Color"].startswith("0000FF")
