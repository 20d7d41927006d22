"""``set_home_mode(device, option_id, option_text)``: a Home Assistant MQTT
``select`` (a mode controller, or any device with a fixed list of options,
such as the water heater's target temperature)."""

from __future__ import annotations

import re
from typing import Callable, Optional

from pydantic import Field, model_validator

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillContext, SkillParams

from ..commands import render_command
from ..devices import SELECT, DeviceSpec
from ..hub import MqttHub
from ._common import MqttSkill, pick_device, verified


class HomeModeParams(SkillParams):
    device: str = Field(default="", max_length=128,
                        description="Mode controller name, e.g. 'home mode' or 'water heater'.",
                        json_schema_extra={"vocabulary": ["select_devices|devices"]})
    option_id: Optional[int] = Field(default=None, ge=1, le=256,
                                     description="1-based position in the device's option list.")
    option_text: Optional[str] = Field(default=None, max_length=128,
                                       description="The option's label, e.g. 'sleep' or '55°C'.")

    @model_validator(mode="after")
    def _one_option(self) -> "HomeModeParams":
        if self.option_id is None and not (self.option_text or "").strip():
            raise ValueError("say which option: option_text (its label) or option_id (its number)")
        return self


def option_key(text: str) -> str:
    """'55 °C', '55°C', '55 degrees' and '55C' all read as '55'."""
    key = re.sub(r"\s+|°|degrees?|celsius", "", text.lower())
    return re.sub(r"(?<=\d)c$", "", key)


class SetHomeMode(MqttSkill):
    """Select a predefined mode or option on a smart-home mode controller (home
    mode, water heater temperature, ...) by its label or its 1-based number.
    Verified by the device's reported option."""

    name = "set_home_mode"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = HomeModeParams
    kind = SELECT
    examples = (
        'switch the house to sleep mode',
        "put the home in away mode, we're leaving",
        'movie night, set the house up for it',
        "we're back home, normal mode please",
        'reading mode for the house',
        'set the water heater to 50 degrees',
        'hot water to 60',
        'change the boiler temperature to 45',
        'the house should be in away mode',
        'activate night mode for the house',
        'set home mode to reading',
    )
    sentences = (
        "(set|switch|change|put) [the] {device} [mode] to {option_text}",
        "set [the] {device}['s] [target] temperature to {option_text}",
        "(activate|enable|switch to) [the] {option_text} mode|device=home mode",
        "set [the] home mode to {option_text}|device=home mode",
        "(select|choose) option {option_id} (on|for) [the] {device}",
    )

    def run(self, params: HomeModeParams, ctx: SkillContext, hub: MqttHub, timeout: float) -> SkillResult:
        spec = pick_device(hub, SELECT, params.device, None, ())
        option = choose_option(spec, params.option_id, params.option_text)
        requested = {"option": option, "option_id": spec.capabilities["options"].index(option) + 1}
        publishes = [(spec.command_topic, render_command(spec, "option", option))]
        return verified(hub, spec, publishes, lambda v: v.get("option") == option,
                        requested, lambda v: {"option": v.get("option")}, ctx, timeout)


def choose_option(spec: DeviceSpec, option_id: Optional[int], option_text: Optional[str]) -> str:
    options: list[str] = spec.capabilities["options"]
    listed = ", ".join(f"{i}={o}" for i, o in enumerate(options, 1))
    if option_id is None and not option_text:
        raise SkillFailure(ResultCode.INVALID, f"name an option_id or option_text; {spec.name} offers {listed}",
                      device=spec.name, options=options)
    by_id = by_text = None
    if option_id is not None:
        if option_id > len(options):
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} has no option {option_id}; it offers {listed}",
                          device=spec.name, options=options)
        by_id = options[option_id - 1]
    if option_text:
        by_text = next((o for o in options if option_key(o) == option_key(option_text)), None)
        if by_text is None:
            raise SkillFailure(ResultCode.REJECTED, f"{spec.name} has no option {option_text!r}; it offers {listed}",
                          device=spec.name, options=options)
    if by_id and by_text and by_id != by_text:
        raise SkillFailure(ResultCode.REJECTED,
                      f"option_id {option_id} is {by_id!r} but option_text says {option_text!r}; give one",
                      device=spec.name, options=options)
    return by_id or by_text  # type: ignore[return-value]


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(SetHomeMode())
