"""Each skill end to end against a real Mosquitto broker and the simulators,
and each result code produced by the situation that should produce it."""

from __future__ import annotations

import time

import pytest

from omniact_iot_mqtt.hub import MqttHub
from omniact_iot_mqtt.simulators import SimulatedHome
from omniact_sdk.actions import ResultCode
from omniact_sdk.validation import StepValidationError

pytestmark = pytest.mark.mqtt


def wait_until(predicate, timeout: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


# -- each skill, end to end ------------------------------------------------


def test_light_on_with_brightness_is_confirmed_by_the_echo(ctx, call, home: SimulatedHome):
    r = call(ctx, "control_light", device="living room light", action="on", brightness=80)
    assert r.code is ResultCode.OK, r.message
    assert r.data["device"] == "Living Room Light"
    assert r.data["requested"] == {"state": "ON", "brightness": 80}
    assert r.data["observed"] == {"state": "ON", "brightness": 80}
    light = home["living room light"]
    assert light.state["state"] == "ON" and light.state["brightness"] == round(0.8 * 255)


def test_zigbee2mqtt_light_uses_its_own_topics_and_scale(ctx, call, home: SimulatedHome, topics):
    r = call(ctx, "control_light", device="reading light", action="on", brightness=50)
    assert r.code is ResultCode.OK, r.message
    assert r.data["protocol"] == "zigbee2mqtt"
    desk = home["reading desk light"]
    assert desk.commands[-1][0] == f"{topics['zigbee2mqtt_base_topic']}/Reading Desk Light/set"
    assert desk.state["brightness"] == 127  # 50 % of 254


def test_light_off_toggle_and_relative_brightness(ctx, call, home: SimulatedHome):
    # the simulated living-room light starts on at 40 %
    r = call(ctx, "control_light", device="Living-Room light", action="brighten")
    assert (r.code, r.data["observed"]["brightness"]) == (ResultCode.OK, 60)
    r = call(ctx, "control_light", device="living room light", action="dim", brightness=50)
    assert (r.code, r.data["observed"]["brightness"]) == (ResultCode.OK, 10)
    r = call(ctx, "control_light", device="living room light", action="toggle")
    assert (r.code, r.data["observed"]["state"]) == (ResultCode.OK, "OFF")
    r = call(ctx, "control_light", device="entrance", action="off")
    assert r.code is ResultCode.OK and r.data["device"] == "Entrance Light"


def test_air_conditioner_mode_temperature_and_fan(ctx, call, home: SimulatedHome):
    r = call(ctx, "control_air_conditioner", action="cool", temperature=24, fan_speed="low")
    assert r.code is ResultCode.OK, r.message
    assert r.data["observed"]["mode"] == "cool" and r.data["observed"]["temperature"] == 24.0
    assert home["air conditioner"].state["fan_mode"] == "low"
    r = call(ctx, "control_AC", action="set", temperature=22.5)  # the paper's alias
    assert r.code is ResultCode.OK and home["air conditioner"].state["temperature"] == 22.5
    r = call(ctx, "control_AC", action="off")
    assert r.code is ResultCode.OK and home["air conditioner"].state["mode"] == "off"
    r = call(ctx, "control_AC", action="on")
    assert r.code is ResultCode.OK and home["air conditioner"].state["mode"] == "cool"


def test_audio_play_pause_resume_volume_stop(ctx, call, home: SimulatedHome):
    r = call(ctx, "play_audio", audio_type="Rain", volume=35)  # action defaults to play
    assert r.code is ResultCode.OK, r.message
    assert r.data["observed"] == {"state": "playing", "audio_type": "rain", "track": "Gentle Rain", "volume": 35}
    assert call(ctx, "play_audio", action="pause").code is ResultCode.OK
    assert home["audio player"].state["state"] == "paused"
    assert call(ctx, "play_audio", action="resume").code is ResultCode.OK
    r = call(ctx, "play_audio", action="play", audio_type="music", track="piano classics")
    assert r.code is ResultCode.OK and r.data["observed"]["track"] == "Piano Classics"
    assert call(ctx, "play_audio", action="set_volume", volume=10).code is ResultCode.OK
    assert call(ctx, "play_audio", action="stop").code is ResultCode.OK
    assert home["audio player"].state == {"state": "stopped", "audio_type": "music",
                                          "track": "Piano Classics", "volume": 10}


def test_home_mode_by_text_and_by_id(ctx, call, home: SimulatedHome):
    r = call(ctx, "set_home_mode", device="home mode", option_text="Sleep")
    assert r.code is ResultCode.OK and home["home mode"].state["option"] == "sleep"
    r = call(ctx, "set_home_mode", device="Home Mode", option_id=4)
    assert r.code is ResultCode.OK and r.data["observed"] == {"option": "movie"}


def test_water_heater_target_temperature_paper_l2_task(ctx, call, home: SimulatedHome):
    # "Set the water heater's target temperature to 55°C."
    r = call(ctx, "set_home_mode", device="water heater", option_text="55 °C")
    assert r.code is ResultCode.OK, r.message
    assert r.data["requested"] == {"option": "55°C", "option_id": 4}
    assert home["water heater"].state["option"] == "55°C"


# -- each result code from its situation -------------------------------------


def test_device_that_ignores_the_command_gives_timeout(ctx, call, home: SimulatedHome):
    home["entrance light"].inject("ignore")
    t0 = time.monotonic()
    r = call(ctx, "control_light", device="entrance light", action="on")
    assert r.code is ResultCode.TIMEOUT, r.message
    assert 0.9 <= time.monotonic() - t0 < 1.6  # command_timeout is 1 s: never hangs
    assert home["entrance light"].state["state"] == "OFF"
    assert call(ctx, "control_light", device="entrance light", action="on").code is ResultCode.OK


def test_device_reporting_another_value_gives_mismatch(ctx, call, home: SimulatedHome):
    home["living room light"].inject("corrupt")
    r = call(ctx, "control_light", device="living room light", action="on", brightness=90)
    assert r.code is ResultCode.MISMATCH, r.message
    assert r.data["requested"]["brightness"] == 90
    assert r.data["observed"]["brightness"] != 90
    home["water heater"].inject("corrupt")
    r = call(ctx, "set_home_mode", device="water heater", option_text="60°C")
    assert r.code is ResultCode.MISMATCH and r.data["observed"]["option"] != "60°C"
    home["air conditioner"].inject("corrupt")
    assert call(ctx, "control_AC", action="set", temperature=21).code is ResultCode.MISMATCH


def test_offline_device_gives_unavailable(ctx, call, home: SimulatedHome, broker_url):
    hub: MqttHub = MqttHub.from_context(ctx)
    assert call(ctx, "control_light", device="entrance light", action="on").code is ResultCode.OK
    lamp = home["entrance light"]
    lamp.go_offline()  # no goodbye: the broker publishes its last will
    spec = hub.directory.resolve("light", "entrance light")
    assert wait_until(lambda: not hub.directory.is_available(spec))
    t0 = time.monotonic()
    r = call(ctx, "control_light", device="entrance light", action="off")
    assert r.code is ResultCode.UNAVAILABLE and "offline" in r.message
    assert time.monotonic() - t0 < 0.2  # known offline: nothing is sent, no waiting
    lamp.go_online(broker_url)
    assert lamp.wait_ready(3)
    assert wait_until(lambda: hub.directory.is_available(spec))
    assert call(ctx, "control_light", device="entrance light", action="off").code is ResultCode.OK


def test_device_dropping_off_while_waiting_gives_unavailable(ctx, call, home: SimulatedHome):
    hub = MqttHub.from_context(ctx)
    assert hub.ready(2) is None
    player = home["audio player"]
    player.inject("ignore")
    import threading

    threading.Timer(0.2, player.go_offline).start()
    t0 = time.monotonic()
    r = call(ctx, "play_audio", audio_type="rain")
    assert r.code is ResultCode.UNAVAILABLE, r.message
    assert time.monotonic() - t0 < 0.9  # before the 1 s timeout


def test_unknown_device_gives_not_found_with_known_names(ctx, call):
    r = call(ctx, "control_light", device="kitchen light", action="on")
    assert r.code is ResultCode.NOT_FOUND
    for name in ("Entrance Light", "Living Room Light", "Reading Desk Light"):
        assert name in r.message
    assert r.data["known"] == ["Entrance Light", "Living Room Light", "Reading Desk Light"]
    r = call(ctx, "set_home_mode", device="garage door", option_text="open")
    assert r.code is ResultCode.NOT_FOUND and "Home Mode" in r.message


def test_values_the_device_cannot_take_are_rejected_before_sending(ctx, call, home: SimulatedHome):
    ac = home["air conditioner"]
    sent = len(ac.commands)
    r = call(ctx, "control_AC", action="cool", temperature=34)  # schema allows 35, this unit 16-30
    assert r.code is ResultCode.REJECTED and "16-30" in r.message
    r = call(ctx, "set_home_mode", device="water heater", option_text="90°C")
    assert r.code is ResultCode.REJECTED and "55°C" in r.message
    r = call(ctx, "play_audio", audio_type="heavy metal")
    assert r.code is ResultCode.REJECTED and "white noise" in r.message
    r = call(ctx, "set_home_mode", device="home mode", option_id=2, option_text="sleep")
    assert r.code is ResultCode.REJECTED  # id and text disagree
    assert len(ac.commands) == sent


def test_out_of_range_parameters_never_reach_the_skill(registry):
    for params in ({"device": "x", "action": "on", "brightness": 150},
                   {"device": "x", "action": "blink"},
                   {"device": "x", "action": "on", "colour": "red"}):
        with pytest.raises(StepValidationError):
            registry.validate_step({"next_step": {"action": "control_light", "parameters": params}})
    with pytest.raises(StepValidationError):
        registry.validate_step({"next_step": {"action": "control_AC",
                                              "parameters": {"action": "cool", "fan_speed": "turbo"}}})


def test_unreachable_broker_gives_unavailable_quickly(call, make_ctx, topics):
    from omniact_iot_mqtt.mosquitto import free_port

    ctx = make_ctx({"mqtt": {"url": f"mqtt://127.0.0.1:{free_port()}", "connect_timeout": 0.5, **topics}})
    t0 = time.monotonic()
    r = call(ctx, "control_light", device="entrance light", action="on")
    assert r.code is ResultCode.UNAVAILABLE
    assert "127.0.0.1" in r.message
    assert time.monotonic() - t0 < 1.5


def test_cancelled_call_stops_waiting(ctx, call, home: SimulatedHome, registry):
    import threading

    home["entrance light"].inject("ignore")
    threading.Timer(0.2, ctx.cancel.cancel, args=("user said stop",)).start()
    r = call(ctx, "control_light", device="entrance light", action="on")
    assert r.code is ResultCode.CANCELLED and "user said stop" in r.message


def test_unnamed_light_uses_the_default_or_asks(call, make_ctx, broker_url, topics, home):
    r = call(make_ctx({"mqtt": {"url": broker_url, **topics}}), "control_light", device="", action="on")
    assert r.code is ResultCode.INVALID and "Entrance Light" in r.message
    ctx = make_ctx({"mqtt": {"url": broker_url, "default_light": "reading desk light", **topics}})
    r = call(ctx, "control_light", device="light", action="on", brightness=80)
    assert r.code is ResultCode.OK and r.data["device"] == "Reading Desk Light"
