"""``control_air_conditioner(action, temperature, fan_speed)``, alias
``control_AC``: a Home Assistant MQTT ``climate`` device (mode, target
temperature and fan mode each on their own command topic, each payload
rendered by its ``*_command_template`` when the device has one; on/off also
on ``power_command_topic`` when announced)."""

from __future__ import annotations

from typing import Any, Callable, Literal, Optional

from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillContext, SkillParams

from ..commands import render_command
from ..devices import CLIMATE, DeviceSpec
from ..hub import MqttHub
from ._common import MqttSkill, pick_device, verified

_AC = "(air conditioner|air conditioning|AC|A/C|aircon)"


class AirConditionerParams(SkillParams):
    action: Literal["on", "off", "cool", "heat", "auto", "dry", "fan_only", "set"] = Field(
        description="on (last or cooling mode), off, a mode, or set (change temperature/fan only).")
    temperature: Optional[float] = Field(default=None, ge=10, le=35, description="Target temperature in °C.")
    fan_speed: Optional[Literal["auto", "low", "medium", "high"]] = Field(default=None, description="Fan speed.")


class ControlAirConditioner(MqttSkill):
    """Control the home air conditioner: switch it on or off, choose a mode,
    set the target temperature (°C) and the fan speed. Verified by the unit's
    state report."""

    name = "control_air_conditioner"
    aliases = ("control_AC",)
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = AirConditionerParams
    kind = CLIMATE
    controls = "climate_devices"  # the world key iot_mqtt publishes for this kind
    examples = (
        'turn the AC on|action=on',
        'switch the air conditioning off|action=off',
        "I'm cold|action=heat",
        "I'm freezing in here|action=heat",
        "it's chilly, warm it up|action=heat",
        "it's too hot in here|action=cool",
        "I'm sweating, cool the place down|action=cool",
        "it's boiling in this room|action=cool",
        'the room is stuffy and humid|action=dry',
        'dehumidify the air|action=dry',
        'just run the fan on the air conditioner|action=fan_only',
        'set the AC to 22 degrees|action=set',
        'make it 21 degrees in here|action=set',
        'change the thermostat to 23|action=set',
        'heat the house to 25 degrees|action=heat',
        'cool the room to 19|action=cool',
        'air conditioner in automatic mode|action=auto',
        'AC fan on high|action=set',
        'turn the AC fan down to low|action=set',
        'put the air con on cooling at 20 with a medium fan|action=cool',
        'turn on the heating|action=heat',
        'switch the heater on|action=heat',
        'raise the temperature to 24|action=set',
        'lower the AC temperature to 18|action=set',
    )
    sentences = (
        f"(turn|switch) on the {_AC}|action=on",
        f"(turn|switch) the {_AC} on|action=on",
        f"(turn|switch) off the {_AC}|action=off",
        f"(turn|switch) the {_AC} off|action=off",
        f"(turn|switch) on the {_AC} (at|to) {{temperature}}[ ](degrees|°C|°)|action=on",
        f"set the {_AC} to {{temperature}}[ ](degrees|°C|°)|action=set",
        "set the (temperature|room temperature) to {temperature}[ ](degrees|°C|°)|action=set",
        f"set the {_AC} to {{action}} [mode]",
        f"(switch|put) the {_AC} (to|in|into) {{action}} mode",
        f"set the {_AC} fan [speed] to {{fan_speed}}|action=set",
        f"set the fan [speed] [of the {_AC}] to {{fan_speed}}|action=set",
        "(cool|cool down) the (room|house|home)|action=cool",
        "(heat|warm|warm up) the (room|house|home)|action=heat",
    )

    def run(self, params: AirConditionerParams, ctx: SkillContext, hub: MqttHub, timeout: float) -> SkillResult:
        spec = pick_device(hub, CLIMATE, "", hub.settings.air_conditioner, ())
        publishes, expect = plan_climate(spec, params, hub.directory.snapshot(spec.uid)[0])
        step = float(spec.capabilities.get("temp_step", 1.0))
        return verified(hub, spec, publishes, climate_matcher(expect, step), expect, _view, ctx, timeout)


def plan_climate(spec: DeviceSpec, params: AirConditionerParams,
                 current: dict[str, Any]) -> tuple[list[tuple[str, Any]], dict[str, Any]]:
    caps = spec.capabilities
    modes: list[str] = caps.get("modes", [])
    topics = spec.command_topics
    expect: dict[str, Any] = {}
    publishes: list[tuple[str, Any]] = []
    mode: Optional[str]
    if params.action == "set":
        if params.temperature is None and params.fan_speed is None:
            raise SkillFailure(ResultCode.INVALID, "action 'set' needs a temperature or a fan_speed")
        mode = None
    elif params.action == "on":
        last = str(current.get("mode") or "")
        active = [m for m in modes if m != "off"]
        mode = last if last in active else ("cool" if "cool" in active else (active[0] if active else None))
        if mode is None:
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} announces no mode other than off")
    else:
        mode = params.action
    if "power" in topics and params.action != "set":  # power_command_topic: on/off beside the mode
        word = caps.get("payload_off", "OFF") if mode == "off" else caps.get("payload_on", "ON")
        publishes.append((topics["power"], render_command(spec, "power", word)))
        if mode == "off" and "off" not in modes:
            mode = None  # switched off by the power topic alone
    if mode is not None:
        if mode not in modes:
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} has no {mode!r} mode; modes: {', '.join(modes)}",
                          device=spec.name, modes=modes)
        publishes.append((topics["mode"], render_command(spec, "mode", mode)))
        expect["mode"] = mode
    if params.temperature is not None:
        lo, hi = float(caps.get("min_temp", 7)), float(caps.get("max_temp", 35))
        if not lo <= params.temperature <= hi:
            raise SkillFailure(ResultCode.REJECTED,
                          f"{params.temperature:g} °C is outside {spec.name}'s range {lo:g}-{hi:g} °C",
                          device=spec.name, min_temp=lo, max_temp=hi)
        if "temperature" not in topics:
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} does not accept a target temperature")
        step = float(caps.get("temp_step", 1.0)) or 1.0
        target = round(round(params.temperature / step) * step, 2)
        publishes.append((topics["temperature"], render_command(spec, "temperature", target)))
        expect["temperature"] = target
    if params.fan_speed is not None:
        fan_modes: list[str] = caps.get("fan_modes", [])
        if "fan_mode" not in topics or params.fan_speed not in fan_modes:
            raise SkillFailure(ResultCode.REJECTED,
                          f"{spec.name} has no fan speed {params.fan_speed!r}; speeds: {', '.join(fan_modes) or 'none'}",
                          device=spec.name, fan_modes=fan_modes)
        publishes.append((topics["fan_mode"], render_command(spec, "fan_mode", params.fan_speed)))
        expect["fan_mode"] = params.fan_speed
    return publishes, expect


def climate_matcher(expect: dict[str, Any], step: float) -> Callable[[dict[str, Any]], bool]:
    def matches(values: dict[str, Any]) -> bool:
        for key, want in expect.items():
            got = values.get(key)
            if key == "temperature":
                try:
                    if abs(float(got) - want) > step / 2 + 1e-6:
                        return False
                except (TypeError, ValueError):
                    return False
            elif str(got) != want:
                return False
        return True

    return matches


def _view(values: dict[str, Any]) -> dict[str, Any]:
    out = {k: values[k] for k in ("mode", "temperature", "fan_mode", "current_temperature") if k in values}
    if "temperature" in out:
        try:
            out["temperature"] = float(out["temperature"])
        except (TypeError, ValueError):
            pass
    return out


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(ControlAirConditioner())
