"""``control_light(device, action, brightness, color_temp, color)``: Home
Assistant lights (schemas default, json, template), Zigbee2MQTT lights and
groups, Tasmota lights. The wanted state is planned here in the device's units
and encoded for its protocol by :mod:`..commands`; the device's state report
confirms it."""

from __future__ import annotations

from typing import Any, Callable, Literal, Optional

from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillContext, SkillParams

from ..colour import NAMES, parse_colour, same_colour
from ..devices import LIGHT, DeviceSpec
from ..hub import MqttHub
from ._common import MqttSkill, pick_device, send_verified

DEFAULT_STEP = 20  # percent, for brighten/dim without a brightness
_GENERIC = ("light", "the light", "lights", "lamp")


class LightParams(SkillParams):
    device: str = Field(default="", max_length=128,
                        description="Light name as discovered, e.g. 'living room light'; empty: the default light.",
                        json_schema_extra={"vocabulary": ["light_devices|devices"]})
    action: Literal["on", "off", "toggle", "brighten", "dim"] = Field(
        description="on (optionally at a brightness), off, toggle, or brighten/dim by a step.",
        # "dim the lamp to 30%" is a level, not a step: said with to/at, brighten and dim mean on.
        json_schema_extra={"with_level": {"brighten": "on", "dim": "on"}})
    brightness: Optional[int] = Field(
        default=None, ge=0, le=100,
        description="Percent. With on: the level to set. With brighten/dim: the step (default 20).")
    color_temp: Optional[int] = Field(
        default=None, ge=1000, le=10000,
        description="White colour temperature in kelvin (2700 warm, 6500 daylight), for lights that have it.")
    color: Optional[str] = Field(
        default=None, max_length=32,
        # The names quoted: a planner takes only one of them (or #rrggbb) as a colour, so "turn the
        # light *on at 60*" is never read as one.
        description="Colour name (" + ", ".join(f"'{n}'" for n in NAMES) + ") or #rrggbb, for colour lights.")


def to_device(percent: int, scale: int) -> int:
    return max(1, round(percent * scale / 100)) if percent > 0 else 0


def to_percent(value: Any, scale: int) -> Optional[int]:
    try:
        return round(float(value) * 100 / scale)
    except (TypeError, ValueError):
        return None


def _state(values: dict[str, Any]) -> Optional[str]:
    state = values.get("state")
    return str(state).upper() if state is not None else None


class ControlLight(MqttSkill):
    """Turn a smart light on or off, set its brightness in percent, or make it
    brighter or dimmer. Verified by the light's own state report."""

    name = "control_light"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = LightParams
    kind = LIGHT
    examples = (
        'turn the light on|action=on',
        'lights on please|action=on',
        'switch the lamp off|action=off',
        'lights off|action=off',
        "it's too dark in here|action=on",
        "I can't see anything, it's so dark|action=on",
        'give me some light|action=on',
        'kill the lights|action=off',
        "shut the lamp off, I'm going to sleep|action=off",
        'no more light please|action=off',
        'make the light brighter|action=brighten',
        'a bit more light please|action=brighten',
        'the light is too dim|action=brighten',
        'the lamp is too bright|action=dim',
        'the light is too harsh, tone it down|action=dim',
        'make it a little darker|action=dim',
        'set the lamp to 40 percent|action=on',
        'light at half brightness|action=on',
        'put the lights at 70%|action=on',
        'dim the lamp to 20 percent|action=on',
        'brighten the light by 10 percent|action=brighten',
        'lower the light by 15%|action=dim',
        'flip the light switch|action=toggle',
        'toggle the lamp|action=toggle',
        'light up the room|action=on',
        'make the light warmer|action=on',
        'cool daylight white in here please|action=on',
        'turn the lamp red|action=on',
        'make the lights blue|action=on',
    )
    sentences = (
        "(turn|switch) on [the] {device}|action=on",
        "(turn|switch) [the] {device} on|action=on",
        "(turn|switch) off [the] {device}|action=off",
        "(turn|switch) [the] {device} off|action=off",
        "(turn|switch) on [the] {device} (to|at) {brightness}[ ]%[ brightness]|action=on",
        "set [the] {device} [brightness] to {brightness}[ ]%|action=on",
        "set [the] brightness of [the] {device} to {brightness}[ ]%|action=on",
        "(turn up|increase|raise) [the] brightness of [the] {device}|action=brighten",
        "(turn up|raise|increase) [the] {device}['s] brightness|action=brighten",
        "(brighten|turn up) [the] {device}|action=brighten",
        "(turn down|decrease|lower) [the] brightness of [the] {device}|action=dim",
        "(turn down|lower|decrease) [the] {device}['s] brightness|action=dim",
        "(dim|turn down) [the] {device}|action=dim",
        "toggle [the] {device}|action=toggle",
        "(turn|make|set) [the] {device} {color}|action=on",
        "set [the] {device} [colour|color] to {color}|action=on",
        "set [the] {device} to {color_temp}[ ](K|kelvin)|action=on",
        "(turn|switch) on the (light|lights) [(to|at) {brightness}[ ]%[ brightness]]|action=on",
        "(turn|switch) off the (light|lights)|action=off",
    )

    def run(self, params: LightParams, ctx: SkillContext, hub: MqttHub, timeout: float) -> SkillResult:
        spec = pick_device(hub, LIGHT, params.device, hub.settings.default_light, _GENERIC)
        relative = params.action in ("toggle", "brighten", "dim")
        current = hub.current_state(spec, timeout) if relative else hub.directory.snapshot(spec.uid)[0]
        want, expect = plan_light(spec, params, current)
        scale = int(spec.capabilities.get("brightness_scale", 255))
        requested: dict[str, Any] = {"state": expect["state"]}
        if "brightness" in expect:
            requested["brightness"] = to_percent(expect["brightness"], scale)
        if params.color_temp is not None and "color_temp" in expect:
            requested["color_temp"] = params.color_temp
        if params.color is not None and "color" in expect:
            requested["color"] = params.color
        return send_verified(hub, spec, want, light_matcher(expect, scale), requested,
                             lambda v: _view(v, scale), ctx, timeout)


def plan_light(spec: DeviceSpec, params: LightParams, current: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The wanted state (device units, see :func:`..commands.encode`) and the
    state that confirms it."""
    want, expect = _plan_level(spec, params, current)
    if want["state"] == "ON":
        style = _plan_colour(spec, params)
        want.update(style)
        expect.update(style)
    elif params.color_temp is not None or params.color is not None:
        raise SkillFailure(ResultCode.INVALID, "a colour or colour temperature needs the light on, not off")
    return want, expect


def _plan_colour(spec: DeviceSpec, params: LightParams) -> dict[str, Any]:
    caps = spec.capabilities
    out: dict[str, Any] = {}
    if params.color_temp is not None:
        if not caps.get("color_temp"):
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} has no adjustable white (colour temperature)",
                               device=spec.name)
        lo, hi = caps["color_temp"]  # mireds
        mireds = round(1e6 / params.color_temp)
        if not lo - 1 <= mireds <= hi + 1:
            raise SkillFailure(ResultCode.REJECTED,
                               f"{params.color_temp} K is outside {spec.name}'s range "
                               f"{round(1e6 / hi)}-{round(1e6 / lo)} K", device=spec.name)
        out["color_temp"] = params.color_temp if caps.get("_color_temp_kelvin") else mireds
    if params.color is not None:
        if not caps.get("color"):
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} is not a colour light", device=spec.name)
        try:
            r, g, b = parse_colour(params.color)
        except ValueError as exc:
            raise SkillFailure(ResultCode.INVALID, str(exc)) from None
        out["color"] = {"r": r, "g": g, "b": b}
    return out


def _plan_level(spec: DeviceSpec, params: LightParams, current: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    scale = int(spec.capabilities.get("brightness_scale", 255))
    dimmable = bool(spec.capabilities.get("dimmable", True))
    action = params.action
    if action == "toggle":
        action = "off" if _state(current) == "ON" else "on"
    if action in ("brighten", "dim") or (action == "on" and params.brightness):
        if not dimmable:
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} cannot be dimmed (on/off only)", device=spec.name)
    if action == "off" or (action == "on" and params.brightness == 0):
        return {"state": "OFF"}, {"state": "OFF"}
    if action == "on":
        if params.brightness is None:
            return {"state": "ON"}, {"state": "ON"}
        level = to_device(params.brightness, scale)
        return {"state": "ON", "brightness": level}, {"state": "ON", "brightness": level}
    # brighten / dim: relative to what the light last reported
    if _state(current) == "ON":
        now = to_percent(current.get("brightness"), scale)
        now = 100 if now is None else now  # on without a level is full brightness
    else:
        now = 0
    step = params.brightness if params.brightness is not None else DEFAULT_STEP
    target = min(100, now + step) if action == "brighten" else max(1, now - step)
    level = to_device(target, scale)
    return {"state": "ON", "brightness": level}, {"state": "ON", "brightness": level}


def light_matcher(expect: dict[str, Any], scale: int) -> Callable[[dict[str, Any]], bool]:
    tolerance = max(1, round(scale / 100))  # devices round percent steps differently

    def matches(values: dict[str, Any]) -> bool:
        if _state(values) != expect["state"]:
            return False
        if "brightness" in expect and not _near(values.get("brightness"), expect["brightness"], tolerance):
            return False
        if "color_temp" in expect:  # devices snap to their own steps
            if not _near(values.get("color_temp"), expect["color_temp"], max(3.0, expect["color_temp"] * 0.02)):
                return False
        if "color" in expect and not same_colour(values.get("color"), expect["color"]):
            return False
        return True

    return matches


def _near(got: Any, want: float, tolerance: float) -> bool:
    try:
        return abs(float(got) - want) <= tolerance
    except (TypeError, ValueError):
        return False


def _view(values: dict[str, Any], scale: int) -> dict[str, Any]:
    out: dict[str, Any] = {"state": _state(values)}
    if values.get("brightness") is not None:
        out["brightness"] = to_percent(values.get("brightness"), scale)
    for key in ("color_temp", "color"):
        if values.get(key) is not None:
            out[key] = values[key]
    return out


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(ControlLight())
