"""``home_state(entity_id)``: the state of a Home Assistant entity through its
REST API (``GET /api/states/<entity_id>``), or offline data in the same shape."""

from __future__ import annotations

import re
from typing import Any, Callable, Optional

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, not_found
from ..settings import ToolSettings

ENTITY_ID = re.compile(r"^[a-z_]+\.[a-z0-9_]+$")
_ATTR_LIMIT = 20  # attributes kept in the result (some entities carry hundreds)


class Params(SkillParams):
    entity_id: str = Field(min_length=1, max_length=255,
                           description="Entity id such as light.entrance, or its friendly name ('entrance light').",
                           json_schema_extra={"vocabulary": ["devices"]})


class Result(ResultModel):
    entity_id: str
    state: str
    friendly_name: Optional[str]
    unit: Optional[str]
    attributes: dict[str, Any]
    last_changed: Optional[str]


class _State(WireModel):
    entity_id: str
    state: str
    attributes: dict[str, Any] = {}
    last_changed: Optional[str] = None


def _result(st: _State) -> Result:
    attrs = {k: v for k, v in list(st.attributes.items())[:_ATTR_LIMIT] if isinstance(v, (str, int, float, bool, list, type(None)))}
    return Result(entity_id=st.entity_id, state=st.state, friendly_name=st.attributes.get("friendly_name"),
                  unit=st.attributes.get("unit_of_measurement"), attributes=attrs, last_changed=st.last_changed)


def _pick(states: list[_State], wanted: str) -> _State:
    by_id = {s.entity_id: s for s in states}
    if wanted in by_id:
        return by_id[wanted]
    key = best_match(wanted, {s.entity_id: [str(s.attributes.get("friendly_name") or "")] for s in states})
    if key is None:
        raise not_found("Home Assistant entity", wanted, [f"{s.entity_id}" for s in states])
    return by_id[key]


def _check_available(result: Result) -> Result:
    # Only "unavailable" means the device cannot be reached. "unknown" is Home
    # Assistant's normal state for an entity with no value yet (a button never
    # pressed, a sensor before its first reading): an answer, not an outage.
    if result.state == "unavailable":
        raise SkillFailure(ResultCode.UNAVAILABLE, f"{result.friendly_name or result.entity_id} is unavailable "
                           "(Home Assistant cannot reach the device)", reason="entity_unavailable",
                           entity_id=result.entity_id, state=result.state)
    return result


class HomeState(WebTool):
    """Read the current state of a smart-home device or sensor (on/off, temperature,
    door open/closed) from the home automation hub."""

    name = "home_state"
    informational = True
    Params = Params
    Result = Result
    Settings = ToolSettings
    service = "home_assistant"
    examples = (
        'is the hallway light on',
        'is the front door open',
        "what's the temperature in the living room",
        'what is the AC set to',
        'is the music playing',
        'which mode is the house in',
        "what's the water heater at right now",
        'check the state of the sensor',
        'are the lights still on',
        'is the air conditioner running',
        'did I leave the garage light on',
        'did someone switch off the porch lamp',
    )
    sentences = (
        "(is|are) [the] {entity_id} (on|off|open|closed)",
        "(what is|what's) the (state|status|reading) of [the] {entity_id}",
        "(check|read) [the] {entity_id} (state|status|sensor|reading)",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        key = env.api_key()
        headers = {"Authorization": f"Bearer {key}"} if key else {}
        http = env.http()
        wanted = params.entity_id.strip()
        if ENTITY_ID.match(wanted):
            resp = http.get(f"{env.url()}/api/states/{wanted}", headers=headers)
            state = parse_wire(_State, resp.json(), "Home Assistant")
        else:  # a friendly name: look it up in the full state list
            resp = http.get(f"{env.url()}/api/states", headers=headers)
            state = _pick(parse_wire(list[_State], resp.json(), "Home Assistant"), wanted)
        return _check_available(_result(state))

    def offline(self, params: Params, env: ToolEnv) -> Result:
        states = parse_wire(list[_State], env.data("home_states"), "offline home_states.json")
        return _check_available(_result(_pick(states, params.entity_id.strip())))

    def result_message(self, result: Result) -> str:
        name = result.friendly_name or result.entity_id.split(".", 1)[-1].replace("_", " ")
        name = name[0].upper() + name[1:]
        if result.state == "unknown":
            return f"{name} has no state yet."
        if result.unit:
            return f"{name} is at {result.state} {result.unit}."
        return f"{name} is {result.state.replace('_', ' ')}."


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(HomeState())
