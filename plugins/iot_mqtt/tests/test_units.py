"""Pure functions: settings, discovery parsing, command planning."""

from __future__ import annotations

import json

import pytest

from omniact_iot_mqtt.devices import Availability
from omniact_iot_mqtt.discovery import UnsupportedDevice, expand, from_homeassistant, from_zigbee2mqtt
from omniact_iot_mqtt.settings import MqttSettings, load_settings, parse_url
from omniact_iot_mqtt.skills.home_mode import option_key
from omniact_iot_mqtt.skills.light import LightParams, plan_light
from omniact_sdk.errors import ConfigError


def test_broker_urls():
    a = parse_url("mqtts://bob:s%40cret@broker.lan")
    assert (a.host, a.port, a.tls, a.username, a.password) == ("broker.lan", 8883, True, "bob", "s@cret")
    assert parse_url("mqtt://127.0.0.1").port == 1883
    with pytest.raises(ValueError, match="mqtt:// or mqtts://"):
        parse_url("http://x:1883")
    with pytest.raises(ConfigError, match="settings.mqtt.url"):
        load_settings({"mqtt": {"url": "ftp://x"}})
    with pytest.raises(ConfigError, match="unknown key"):
        load_settings({"mqtt": {"urll": "mqtt://x"}})


def test_password_from_environment(monkeypatch):
    s = MqttSettings(url="mqtt://x", username="u", password_env="OMNIACT_TEST_MQTT_PW")
    with pytest.raises(ValueError, match="OMNIACT_TEST_MQTT_PW"):
        s.resolved_password()
    monkeypatch.setenv("OMNIACT_TEST_MQTT_PW", "hunter2")
    assert s.resolved_password() == "hunter2"


def test_templates_are_jinja2_in_a_sandbox():
    from omniact_iot_mqtt.templates import TemplateError, compile_template

    assert compile_template("{{ value_json.mode }}").render_value(b'{"mode": "cool"}') == "cool"
    assert compile_template("{{value_json['fan mode']}}").render_value(b'{"fan mode": "low"}') == "low"
    assert compile_template("{{ value_json.t | float * 2 }}").render_value(b'{"t": 10.5}') == "21.0"
    assert compile_template("{{ 'ON' if value_json.POWER == 'on' else 'OFF' }}").render_value(b'{"POWER":"on"}') == "ON"
    assert compile_template("{{ value | int * 10 }}").render_value(b"7") == "70"
    assert compile_template('{"mode": "{{ value }}"}').render(value="heat") == '{"mode": "heat"}'
    assert compile_template("{{ value_json.missing }}").render_value(b"{}") is None  # absent key: no value
    assert compile_template(None) is None and compile_template("{{ value }}") is None  # raw payload
    with pytest.raises(TemplateError, match="does not compile"):
        compile_template("{{ value_json.x ")
    with pytest.raises(TemplateError):  # the sandbox: no reaching into Python from a network template
        compile_template("{{ value.__class__.__mro__[1].__subclasses__() }}").render_value(b"x")


def test_abbreviations_and_base_topic():
    cfg = expand({"~": "dev/1", "cmd_t": "~/set", "stat_t": "state/~", "avty": [{"t": "~/lwt"}], "dev": {"ids": ["a"]}})
    assert cfg["command_topic"] == "dev/1/set" and cfg["state_topic"] == "state/dev/1"
    assert cfg["availability"][0]["topic"] == "dev/1/lwt" and cfg["device"]["identifiers"] == ["a"]


def test_friendly_names_follow_home_assistant():
    payload = json.dumps({"name": "Target Temperature", "cmd_t": "w/set", "ops": ["a", "b"],
                          "dev": {"name": "Water Heater", "ids": ["w"]}}).encode()
    spec = from_homeassistant("homeassistant/select/wh/config", payload, "homeassistant")
    assert spec is not None and spec.name == "Water Heater Target Temperature"
    assert "Water Heater" in spec.aliases and spec.uid == "select.wh"
    assert from_homeassistant("homeassistant/sensor/x/config", b"{}", "homeassistant") is None
    with pytest.raises(UnsupportedDevice, match="options"):
        from_homeassistant("homeassistant/select/y/config", b'{"cmd_t": "y"}', "homeassistant")


def test_zigbee2mqtt_device_list():
    devices = [{"friendly_name": "Coordinator", "type": "Coordinator"},
               {"friendly_name": "hall/bulb", "ieee_address": "0x1",
                "definition": {"exposes": [{"type": "light", "features": [
                    {"property": "state"}, {"property": "brightness", "value_max": 254}]}]}},
               {"friendly_name": "plug", "definition": {"exposes": [{"type": "switch"}]}}]  # no state feature
    [light] = from_zigbee2mqtt(json.dumps(devices).encode(), "z2m")
    assert (light.command_topic, light.capabilities["brightness_scale"]) == ("z2m/hall/bulb/set", 254)
    assert list(light.state_fields) == ["z2m/hall/bulb"]
    avail = light.availability[0]
    assert avail.parse(b'{"state":"online"}') is True and avail.parse(b"offline") is False
    assert light.availability_required is False  # Zigbee2MQTT's availability feature is off by default


def test_availability_payloads():
    a = Availability("t", "up", "down")
    assert (a.parse(b"up"), a.parse(b"down"), a.parse(b"??")) == (True, False, None)


def test_light_plans_in_device_units():
    spec = from_zigbee2mqtt(json.dumps([{"friendly_name": "b", "definition": {"exposes": [
        {"type": "light", "features": [{"property": "state"}, {"property": "brightness", "value_max": 254}]}]}}]).encode(),
        "z")[0]
    cmd, expect = plan_light(spec, LightParams(device="b", action="on", brightness=80), {})
    assert cmd == {"state": "ON", "brightness": 203} == expect
    cmd, _ = plan_light(spec, LightParams(device="b", action="brighten"), {"state": "ON", "brightness": 254})
    assert cmd["brightness"] == 254  # capped at 100 %
    cmd, _ = plan_light(spec, LightParams(device="b", action="dim", brightness=90), {"state": "ON", "brightness": 127})
    assert cmd["brightness"] == 3  # 1 %: dimming never switches off
    assert plan_light(spec, LightParams(device="b", action="on", brightness=0), {})[0] == {"state": "OFF"}
    assert plan_light(spec, LightParams(device="b", action="toggle"), {"state": "ON"})[0] == {"state": "OFF"}


def test_option_labels():
    assert option_key("55 °C") == option_key("55°C") == option_key("55 degrees") == option_key("55C") == "55"
    assert option_key("Sleep") == "sleep"


def test_media_player_extension_schema():
    """The documented JSON schema of this project's media player extension
    matches what the simulator announces and the skill sends."""
    jsonschema = pytest.importorskip("jsonschema")
    from importlib import resources

    from omniact_iot_mqtt.simulators import SimAudioPlayer
    from omniact_iot_mqtt.skills.audio_player import AudioParams, plan_audio

    schema = json.loads(resources.files("omniact_iot_mqtt").joinpath(
        "data/media_player_omniact_json.schema.json").read_text("utf-8"))
    player = SimAudioPlayer("Audio Player")
    [(topic, config)] = player.discovery()
    jsonschema.validate(expand(config), {**schema, "$ref": "#/$defs/config"})
    jsonschema.validate(player.state, {**schema, "$ref": "#/$defs/state"})
    spec = from_homeassistant(topic, json.dumps(config).encode(), "homeassistant")
    command, _ = plan_audio(spec, AudioParams(action="play", audio_type="rain", volume=20))
    jsonschema.validate(command, {**schema, "$ref": "#/$defs/command"})
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"action": "rewind"}, {**schema, "$ref": "#/$defs/command"})


def test_commands_are_encoded_per_schema():
    from omniact_iot_mqtt.commands import encode

    payload = json.dumps({"name": "L", "cmd_t": "l/set", "bri_cmd_t": "l/bri", "rgb_cmd_t": "l/rgb",
                          "on_cmd_type": "first", "bri_cmd_tpl": "{{ value // 2 }}"}).encode()
    spec = from_homeassistant("homeassistant/light/l/config", payload, "homeassistant")
    want = {"state": "ON", "brightness": 200, "color": {"r": 1, "g": 2, "b": 3}}
    assert encode(spec, want) == [("l/set", "ON"), ("l/bri", "100"), ("l/rgb", "1,2,3")]
    spec.capabilities["on_command_type"] = "brightness"
    assert encode(spec, {"state": "ON", "brightness": 10}) == [("l/bri", "5")]
    assert encode(spec, {"state": "OFF"}) == [("l/set", "OFF")]
    z2m = from_zigbee2mqtt(json.dumps([{"friendly_name": "s", "ieee_address": "0x2", "definition": {"exposes": [
        {"type": "switch", "endpoint": "l1", "features": [{"name": "state", "property": "state_l1"}]},
        {"type": "switch", "endpoint": "l2", "features": [{"name": "state", "property": "state_l2"}]}]}}]).encode(), "z")
    assert [s.name for s in z2m] == ["s l1", "s l2"]
    assert encode(z2m[1], {"state": "ON"}) == [("z/s/set", {"state_l2": "ON"})]
    assert z2m[1].read("z/s", b'{"state_l1": "ON", "state_l2": "OFF"}') == {"state": "OFF"}
    assert z2m[0].get_request == ("z/s/get", '{"state_l1": ""}')
