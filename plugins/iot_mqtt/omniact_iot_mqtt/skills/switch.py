"""``control_switch(device, action)``: smart plugs and relays: a Home
Assistant ``switch``, a Zigbee2MQTT switch (each endpoint of a multi-gang
one, and groups of them) or a Tasmota relay. Verified by the device's state
echo (Tasmota: its ``stat/`` answer, not telemetry)."""

from __future__ import annotations

from typing import Any, Callable, Literal, Optional

from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, SkillResult
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillContext, SkillParams

from ..devices import SWITCH
from ..hub import MqttHub
from ._common import MqttSkill, pick_device, send_verified

_GENERIC = ("plug", "the plug", "smart plug", "switch", "socket", "outlet")


class SwitchParams(SkillParams):
    device: str = Field(default="", max_length=128,
                        description="Plug or switch name as discovered, e.g. 'coffee machine'; empty: the only one.",
                        json_schema_extra={"vocabulary": ["switch_devices|devices"]})
    action: Literal["on", "off", "toggle"] = Field(description="Switch it on, off, or the other way round.")


def _state(values: dict[str, Any]) -> Optional[str]:
    state = values.get("state")
    return str(state).upper() if state is not None else None


class ControlSwitch(MqttSkill):
    """Switch a smart plug or relay (and whatever is plugged into it) on or
    off. Verified by the plug's own state report."""

    name = "control_switch"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = SwitchParams
    kind = SWITCH
    examples = (
        'turn on the coffee machine|action=on',
        'switch the fan plug off|action=off',
        'power up the kettle|action=on',
        'cut the power to the heater|action=off',
        'plug on please|action=on',
        'turn the smart plug off|action=off',
        'flip the socket|action=toggle',
        'start the dehumidifier|action=on',
        'stop the space heater|action=off',
    )
    sentences = (
        "(turn|switch|power) on [the] {device}|action=on",
        "(turn|switch|power) [the] {device} on|action=on",
        "(turn|switch|power) off [the] {device}|action=off",
        "(turn|switch|power) [the] {device} off|action=off",
        "toggle [the] {device}|action=toggle",
    )

    def run(self, params: SwitchParams, ctx: SkillContext, hub: MqttHub, timeout: float) -> SkillResult:
        spec = pick_device(hub, SWITCH, params.device, None, _GENERIC)
        state = {"on": "ON", "off": "OFF"}.get(params.action)
        if state is None:  # toggle: from the state the plug reports (asked for when unknown)
            state = "OFF" if _state(hub.current_state(spec, timeout)) == "ON" else "ON"
        return send_verified(hub, spec, {"state": state}, lambda v: _state(v) == state, {"state": state},
                             lambda v: {"state": _state(v)}, ctx, timeout)


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(ControlSwitch())
