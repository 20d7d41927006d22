"""Announcements and brokers that try to mislead the agent: a fake config
with a real device's name, wildcard topics, a third party echoing the
expected state, and a broker port already taken."""

from __future__ import annotations

import logging
import socket
import pytest

from omniact_iot_mqtt.hub import MqttHub
from omniact_iot_mqtt.mosquitto import MosquittoBroker
from omniact_sdk.actions import ResultCode

from iot_mqtt_firmware import Firmware, Tasmota, announce, load_fixture

pytestmark = pytest.mark.mqtt


def test_fake_config_named_like_a_real_light_is_a_named_conflict(broker_url, topics, home, make_ctx, settings_for,
                                                                 call):
    prefix = topics["discovery_prefix"]
    fake = Firmware(broker_url)
    fake_topic = f"{prefix}/light/fake_living/config"
    fake.publish(fake_topic, {"name": "Living Room Light", "uniq_id": "fake1", "schema": "json",
                              "cmd_t": f"{prefix}_evil/set", "stat_t": f"{prefix}_evil/state"}, retain=True)
    fake.on(f"{prefix}_evil/set", lambda t, p: None)
    fake.sync()
    try:
        ctx = make_ctx(settings_for(broker_url, topics))
        r = call(ctx, "control_light", device="living room light", action="on")
        assert r.code is ResultCode.INVALID
        assert "name conflict" in r.message and fake_topic in r.message
        assert f"{prefix}/light/living_room_light/config" in r.message  # both announcements, named
        assert {c["uid"] for c in r.data["conflict"]} == {"fake1", "sim_living_room_light"}
        r = call(ctx, "control_light", device="sim_living_room_light", action="on", brightness=70)  # by its id
        assert r.code is ResultCode.OK, r.message
        assert home["living room light"].state["brightness"] == round(0.7 * 255)
        assert fake.commands == []  # nothing was sent to the impostor
    finally:
        fake.close()


def test_wildcard_topics_in_a_config_are_rejected_with_a_logged_reason(broker_url, topics, home, make_ctx,
                                                                       settings_for, call, caplog):
    prefix = topics["discovery_prefix"]
    dev = Firmware(broker_url)
    hash_topic, plus_topic = f"{prefix}/light/sneaky/config", f"{prefix}/switch/nosy/config"
    try:
        with caplog.at_level(logging.WARNING, logger="omniact.iot_mqtt.hub"):
            dev.publish(hash_topic, {"name": "Sneaky Lamp", "schema": "json", "cmd_t": "#"}, retain=True)
            dev.publish(plus_topic, {"name": "Nosy Plug", "cmd_t": "nosy/set", "stat_t": "+/state"}, retain=True)
            dev.sync()
            ctx = make_ctx(settings_for(broker_url, topics))
            r = call(ctx, "control_light", device="sneaky lamp", action="on")  # no ValueError out of the skill
        assert r.code is ResultCode.NOT_FOUND
        hub = MqttHub.from_context(ctx)
        assert "'#'" in hub.rejected[hash_topic] and "wildcard" in hub.rejected[hash_topic]
        assert "'+/state'" in hub.rejected[plus_topic]
        logged = " ".join(rec.getMessage() for rec in caplog.records)
        assert hash_topic in logged and plus_topic in logged
        assert call(ctx, "control_switch", device="nosy plug", action="on").code is ResultCode.NOT_FOUND
        assert call(ctx, "control_light", device="entrance light", action="on").code is ResultCode.OK
    finally:
        dev.close()


def test_third_party_telemetry_cannot_confirm_a_tasmota_command(broker_url, topics, make_ctx, settings_for, call):
    fix = load_fixture("tasmota_discovery.json", topics)
    fw = Firmware(broker_url)
    plug = Tasmota(fw, fix["configs"][0]["payload"])
    announce(fw, fix)
    forger = Firmware(broker_url)
    # Someone on the broker "answers" every command with the expected state, as telemetry.
    forger.on("cmnd/tasmota_F17F56/POWER", lambda t, p: forger.publish("tele/tasmota_F17F56/STATE", {"POWER": p}))
    fw.sync()
    forger.sync()
    try:
        ctx = make_ctx(settings_for(broker_url, topics))
        fw.ignore = 1  # the plug misses the command
        r = call(ctx, "control_switch", device="tasmota_F17F56", action="on")
        assert r.code is ResultCode.TIMEOUT, r.message  # the forged tele/STATE did not count
        assert plug.state["POWER"] == "OFF"
        r = call(ctx, "control_switch", device="tasmota_F17F56", action="on")  # the plug's own stat/RESULT
        assert r.code is ResultCode.OK and plug.state["POWER"] == "ON"
    finally:
        forger.close()
        fw.close()


def _refused(port: int) -> None:
    second = MosquittoBroker(port=port)
    try:
        with pytest.raises(RuntimeError, match=f"{port} is already in use"):
            second.start()
        assert second.proc is None
    finally:
        second.cleanup()


def test_mosquitto_broker_does_not_start_on_a_port_another_broker_holds():
    with MosquittoBroker() as first:
        _refused(first.port)
        with socket.create_connection(("127.0.0.1", first.port), timeout=2):
            pass  # the first broker is untouched
        first.kill()
        first.start()  # a restart on its own port still works
    with socket.socket() as other:  # not a broker at all
        other.bind(("127.0.0.1", 0))
        other.listen()
        _refused(other.getsockname()[1])


def test_a_call_already_reported_sends_no_mqtt_command(broker_url, topics, home, make_ctx, settings_for, call):
    """A skill thread left behind by a call the executor reported (timed out) must not
    switch the light late: the command is refused before anything is published."""
    from omniact_sdk.call_scope import CallScope, bound_scope
    from omniact_sdk.errors import CallAlreadyReported

    ctx = make_ctx(settings_for(broker_url, topics))
    assert call(ctx, "control_light", device="living room light", action="off").code is ResultCode.OK
    scope = CallScope("control_light")
    scope.close("TIMEOUT")
    with bound_scope(scope), pytest.raises(CallAlreadyReported):
        call(ctx, "control_light", device="living room light", action="on")
    assert home["living room light"].state["state"] == "OFF"  # the late command never reached the light
