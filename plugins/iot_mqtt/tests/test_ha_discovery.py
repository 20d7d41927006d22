"""Home Assistant discovery in full: the abbreviation table, the birth
message, and the fault cases (a config changed at run time, removed by an
empty retained payload, malformed)."""

from __future__ import annotations

import json
import logging
import time

import pytest

from omniact_iot_mqtt.discovery import abbreviation_tables, expand, parse_homeassistant
from omniact_iot_mqtt.hub import MqttHub
from omniact_sdk.actions import ResultCode

from iot_mqtt_firmware import Firmware, HaSwitch, JsonLight, load_fixture

FIXTURES_WITH_CONFIGS = ("ha_switch_irrigation.json", "ha_light_json_kitchen.json", "ha_light_default_office_rgb.json",
                         "ha_light_template_shelly_bulb.json", "ha_climate_study.json", "ha_device_based.json")


def _abbreviate(value, table):
    if isinstance(value, dict):
        return {table.get(k, k): _abbreviate(v, table) for k, v in value.items()}
    if isinstance(value, list):
        return [_abbreviate(v, table) for v in value]
    return value


def test_abbreviation_table_is_home_assistants_and_complete():
    tables = abbreviation_tables()
    short = tables["abbreviations"]
    # Home Assistant's table (core abbreviations.py) has 254 entity keys and 9 device keys; plus the
    # documented newer ones device-based discovery needs.
    assert len(short) >= 254 + 7 and len(tables["device"]) >= 9 + 2
    for key, full in {"act_t": "action_topic", "avty": "availability", "bri_scl": "brightness_scale",
                      "clr_temp_cmd_tpl": "color_temp_command_template", "cmd_on_tpl": "command_on_template",
                      "fan_mode_cmd_tpl": "fan_mode_command_template", "hum_state_tpl": "target_humidity_state_template",
                      "on_cmd_type": "on_command_type", "pl_avail": "payload_available", "pow_cmd_t": "power_command_topic",
                      "pow_cmd_tpl": "power_command_template", "rgb_cmd_t": "rgb_command_topic",
                      "stat_val_tpl": "state_value_template", "t": "topic", "whit_scl": "white_scale",
                      "xy_val_tpl": "xy_value_template", "cmps": "components", "o": "origin", "p": "platform"}.items():
        assert short[key] == full, key
    assert tables["device"]["mf"] == "manufacturer" and tables["origin"]["url"] == "support_url"
    assert len(set(short.values())) == len(short)  # one abbreviation per full name


@pytest.mark.parametrize("name", FIXTURES_WITH_CONFIGS)
def test_every_key_the_parsers_read_is_expanded(name):
    """Each published config, every key abbreviated with the table, parses to
    the same devices as written: no key the parsers read escapes the table."""
    tables = abbreviation_tables()
    inverse = {full: short for short, full in tables["abbreviations"].items() if short != full}
    topics = {"discovery_prefix": "homeassistant", "tasmota_discovery_prefix": "tasmota/discovery"}
    changed = 0
    for cfg in load_fixture(name, topics)["configs"]:
        plain, problems = parse_homeassistant(cfg["topic"], json.dumps(cfg["payload"]).encode(), "homeassistant")
        assert plain and not problems, problems
        short = _abbreviate(cfg["payload"], inverse)
        if "device" in short or "dev" in short:
            dev_inverse = {f: s for s, f in tables["device"].items()}
            key = "dev" if "dev" in short else "device"
            short[key] = {dev_inverse.get(k, k): v for k, v in short[key].items()}
        changed += short != cfg["payload"]
        again, problems = parse_homeassistant(cfg["topic"], json.dumps(short).encode(), "homeassistant")
        assert not problems and [vars(s) for s in again] == [vars(s) for s in plain]
    assert changed  # each fixture has a config written with full keys


def test_base_topic_and_device_blocks_expand():
    cfg = expand({"~": "dev/1", "cmd_t": "~/set", "stat_t": "state/~", "avty": [{"t": "~/lwt"}],
                  "dev": {"ids": ["a"], "mf": "Acme", "sn": "42"}, "o": {"name": "fw", "sw": "1.0"}})
    assert cfg["command_topic"] == "dev/1/set" and cfg["state_topic"] == "state/dev/1"
    assert cfg["availability"][0]["topic"] == "dev/1/lwt"
    assert cfg["device"] == {"identifiers": ["a"], "manufacturer": "Acme", "serial_number": "42"}
    assert cfg["origin"] == {"name": "fw", "sw_version": "1.0"}


@pytest.mark.mqtt
def test_birth_message_brings_devices_that_announce_only_on_it(broker_url, topics, make_ctx, settings_for, call):
    prefix = topics["discovery_prefix"]
    fw = Firmware(broker_url)
    cfg = {"name": "Fan plug", "cmd_t": f"{prefix}_dev/fan/set", "stat_t": f"{prefix}_dev/fan/state"}
    plug = HaSwitch(fw, cfg)
    births = []

    def on_birth(_t, payload):  # ESPHome and others re-announce (not retained) when HA comes online
        births.append(payload)
        if payload == "online":
            fw.publish(f"{prefix}/switch/fan/config", cfg)
            fw.publish(cfg["stat_t"], "OFF")

    fw.on(f"{prefix}/status", on_birth)
    fw.sync()
    try:
        ctx = make_ctx(settings_for(broker_url, topics))
        hub = MqttHub.from_context(ctx)
        assert hub.ready(3) is None
        deadline = time.monotonic() + 5  # the answer to the birth message comes after the sync
        while not hub.devices("switch") and time.monotonic() < deadline:
            time.sleep(0.01)
        r = call(ctx, "control_switch", device="fan plug", action="on")
        assert r.code is ResultCode.OK, r.message
        assert births == ["online"] and plug.state == "ON"
        quiet = make_ctx(settings_for(broker_url, topics, birth_message=False))
        assert call(quiet, "control_switch", device="fan plug", action="on").code is ResultCode.NOT_FOUND
        assert births == ["online"]
    finally:
        fw.close()


@pytest.mark.mqtt
def test_config_changed_at_run_time_is_picked_up(broker_url, topics, make_ctx, settings_for, call):
    prefix = topics["discovery_prefix"]
    fw = Firmware(broker_url)
    old = JsonLight(fw, f"{prefix}_dev/lamp/old", f"{prefix}_dev/lamp/state")
    new = JsonLight(fw, f"{prefix}_dev/lamp/new", f"{prefix}_dev/lamp/state")
    config = {"name": "Hall Lamp", "uniq_id": "hall1", "schema": "json", "brightness": True,
              "cmd_t": f"{prefix}_dev/lamp/old", "stat_t": f"{prefix}_dev/lamp/state"}
    fw.publish(f"{prefix}/light/hall/config", config, retain=True)
    fw.sync()
    try:
        ctx = make_ctx(settings_for(broker_url, topics))
        assert call(ctx, "control_light", device="hall lamp", action="on").code is ResultCode.OK
        assert old.state["state"] == "ON"
        hub = MqttHub.from_context(ctx)
        fw.publish(f"{prefix}/light/hall/config", {**config, "cmd_t": f"{prefix}_dev/lamp/new", "name": "Hall Light"},
                   retain=True)
        deadline = time.monotonic() + 3
        while hub.devices("light")[0].name != "Hall Light" and time.monotonic() < deadline:
            time.sleep(0.01)
        r = call(ctx, "control_light", device="hall light", action="on", brightness=20)
        assert r.code is ResultCode.OK, r.message
        assert new.state["brightness"] == 51 and old.state["brightness"] != 51
        assert [d.name for d in hub.devices()] == ["Hall Light"]  # replaced, not added
    finally:
        fw.close()


@pytest.mark.mqtt
def test_malformed_config_is_logged_once_with_its_topic_and_the_home_works(
        broker_url, topics, make_ctx, settings_for, call, home, caplog):
    prefix = topics["discovery_prefix"]
    fw = Firmware(broker_url)
    bad = f"{prefix}/light/broken/config"
    try:
        with caplog.at_level(logging.WARNING, logger="omniact.iot_mqtt.hub"):
            fw.publish(bad, b'{"name": "Broken", "cmd_t": ', retain=True)
            ctx = make_ctx(settings_for(broker_url, topics))
            hub = MqttHub.from_context(ctx)
            assert hub.ready(3) is None
            fw.publish(bad, b'{"name": "Broken", "cmd_t": ', wait=True)  # the device sends it again
            fw.publish(f"{prefix}/light/tpl/config", {"name": "T", "schema": "template", "cmd_t": "x/set",
                                                      "command_on_template": "{{ on", "command_off_template": "off"},
                       retain=True, wait=True)
            assert hub.ready(3) is None
            r = call(ctx, "control_light", device="living room light", action="on")
            assert r.code is ResultCode.OK, r.message
        warnings = [rec.getMessage() for rec in caplog.records if bad in rec.getMessage()]
        assert len(warnings) == 1 and "not JSON" in warnings[0]
        assert "does not compile" in hub.rejected[f"{prefix}/light/tpl/config"]
        assert call(ctx, "control_light", device="broken", action="on").code is ResultCode.NOT_FOUND
    finally:
        fw.close()
