"""Skill model, registry, strict schema export and step validation."""

from __future__ import annotations

import json
from typing import Literal, Optional

import pytest
from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, PlannerStep, ResultCode, SkillResult
from omniact_sdk.errors import DuplicateNameError
from omniact_sdk.schema import is_strict, to_strict_schema
from omniact_sdk.skills import Skill, SkillContext, SkillParams, SkillRegistry, skill
from omniact_sdk.validation import StepValidationError


class LightParams(SkillParams):
    device: str = Field(description="light name")
    action: Literal["on", "off"] = "on"
    brightness: int = Field(default=100, ge=0, le=100)


class ControlLight(Skill):
    """Turn a light on or off or set its brightness."""

    name = "control_light"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = LightParams
    executed: list = []

    def execute(self, params, ctx):
        self.executed.append(params)
        return SkillResult.success()


class PickParams(SkillParams):
    item_name: str
    source: str
    target: str


class PickAndPlace(Skill):
    """Move a visible object."""

    name = "pick_and_place"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    Params = PickParams
    aliases = ("pick_place",)

    def execute(self, params, ctx):
        return SkillResult.success()


@pytest.fixture
def registry() -> SkillRegistry:
    reg = SkillRegistry()
    reg.register(ControlLight)
    reg.register(PickAndPlace())
    return reg


def _step(action, parameters, **extra):
    return json.dumps({"next_step": {"action": action, "parameters": parameters, **extra}})


def test_registry_lookup_alias_and_duplicates(registry):
    assert registry.get("pick_place").name == "pick_and_place"
    assert registry.names() == ["control_light", "pick_and_place"]
    with pytest.raises(DuplicateNameError):
        registry.register(ControlLight())
    with pytest.raises(KeyError, match="did you mean control_light"):
        registry.get("control_lihgt")


def test_invalid_skill_definitions_are_rejected(registry):
    class NoName(Skill):
        action_type = ActionType.TOOL
        domain = Domain.CYBER

        def execute(self, params, ctx): ...

    with pytest.raises(TypeError, match="missing skill attributes"):
        registry.register(NoName())

    class BadName(NoName):
        name = "has space"

    with pytest.raises(ValueError, match="identifier"):
        registry.register(BadName())


def test_action_space_schemas_are_strict(registry):
    space = registry.action_space()
    assert [s["name"] for s in space] == ["control_light", "pick_and_place"]
    light = space[0]["parameters"]
    assert is_strict(light)
    assert set(light["required"]) == {"device", "action", "brightness"}
    assert light["additionalProperties"] is False
    assert space[0]["description"].startswith("Turn a light")
    tools = registry.openai_tools()
    assert tools[0]["function"]["strict"] is True


def test_strict_schema_handles_nested_and_optional():
    class Inner(SkillParams):
        x: int
        note: Optional[str] = None

    class Outer(SkillParams):
        inner: Inner
        items: list[Inner] = []

    schema = to_strict_schema(Outer.model_json_schema())
    assert is_strict(schema)
    inner = schema["$defs"]["Inner"]
    assert inner["required"] == ["x", "note"] and inner["additionalProperties"] is False
    assert "default" not in json.dumps(schema)


def test_valid_step_binds_calls_without_executing(registry):
    ControlLight.executed.clear()
    step = registry.validate_step(_step("control_light", {"device": "entrance", "brightness": 80}))
    [call] = step.calls
    assert call.skill.name == "control_light"
    assert call.params.brightness == 80 and call.params.action == "on"
    assert ControlLight.executed == []


def test_null_for_defaulted_field_means_default(registry):
    step = registry.validate_step(_step("control_light", {"device": "d", "action": None, "brightness": None}))
    assert step.calls[0].params.brightness == 100


def test_paper_step_shape_and_parallel_calls(registry):
    raw = {
        "current_step_analysis": {"visual_state": "tray with pillbox", "task_progress": "none",
                                  "next_action_reasoning": "pick first"},
        "next_step": [
            {"step_number": 1, "agent": "ur5e_arm", "location": "home", "action": "pick_and_place",
             "action_type": "act", "parameters": {"item_name": "pillbox", "source": "tray", "target": "basket"}},
            {"step_number": 1, "action": "control_light", "action_type": "tool",
             "parameters": {"device": "desk", "action": "on", "brightness": 80}},
        ],
        "needs_human_input": False,
        "human_question": None,
    }
    step = registry.validate_step(raw)
    assert [c.name for c in step.calls] == ["pick_and_place", "control_light"]


def test_final_step_and_human_question(registry):
    assert registry.validate_step({"next_step": None}).is_final
    step = registry.validate_step({"next_step": None, "needs_human_input": True, "user_question": "Which bowl?"})
    assert not step.is_final and step.step.user_question == "Which bowl?"
    with pytest.raises(StepValidationError, match="no question"):
        registry.validate_step({"next_step": None, "needs_human_input": True})


@pytest.mark.parametrize(
    "raw, fragment",
    [
        ("not json", "not valid JSON"),
        ("[1, 2]", "expected a JSON object"),
        (_step("contrl_light", {"device": "d"}), "closest: control_light"),
        (_step("teleport", {}), "known skills"),
        (_step("control_light", {}), "next_step.parameters.device: required parameter is missing"),
        (_step("control_light", {"device": "d", "colour": "red"}), "parameters.colour: unexpected parameter"),
        (_step("control_light", {"device": "d", "brightness": "very"}), "parameters.brightness"),
        (_step("control_light", {"device": "d", "brightness": 300}), "less than or equal to 100"),
        (_step("control_light", {"device": "d", "action": "blink"}), "parameters.action"),
        (_step("control_light", {"device": "d"}, action_type="act"), "is a 'tool' action, not 'act'"),
        (json.dumps({"next_step": {"parameters": {}}}), "next_step.action"),
        (json.dumps({"next_step": {"action": "control_light"}, "surprise": 1}), "surprise"),
        ("x" * 70000, "the limit is"),
        ("[" * 100000 + "]" * 100000, "limit"),
    ],
)
def test_invalid_steps_give_actionable_errors(registry, raw, fragment):
    with pytest.raises(StepValidationError) as info:
        registry.validate_step(raw)
    assert fragment in info.value.feedback()


def test_all_errors_are_collected(registry):
    raw = {"next_step": [{"action": "control_light", "parameters": {}},
                         {"action": "pick_and_place", "parameters": {"item_name": 3}}]}
    with pytest.raises(StepValidationError) as info:
        registry.validate_step(raw)
    paths = {i.path for i in info.value.issues}
    assert "next_step[0].parameters.device" in paths
    assert "next_step[1].parameters.source" in paths


def test_function_skill_decorator():
    @skill(action_type="tool")
    def current_time(ctx, timezone: str = "UTC") -> dict:
        """Tell the time in a time zone."""
        return {"timezone": timezone}

    reg = SkillRegistry()
    reg.register(current_time)
    [call] = reg.validate_step(_step("current_time", {"timezone": "Europe/Paris"})).calls
    result = call.skill.execute(call.params, SkillContext())
    assert result.code is ResultCode.OK and result.data == {"timezone": "Europe/Paris"}
    assert reg.action_space()[0]["description"] == "Tell the time in a time zone."

    with pytest.raises(TypeError, match="annotation"):
        @skill(action_type="tool")
        def untyped(x): ...


def test_skill_result_helpers():
    assert SkillResult.success("done", n=1).data == {"n": 1}
    with pytest.raises(ValueError):
        SkillResult.failure(ResultCode.OK, "no")
    assert not SkillResult.failure(ResultCode.TIMEOUT, "late").ok


def test_planner_step_calls_property():
    assert PlannerStep().calls == [] and PlannerStep().is_final


def test_context_device_lookup_errors():
    ctx = SkillContext(devices={"lamp": object()})
    with pytest.raises(LookupError, match="known: lamp"):
        ctx.device("arm", object)
    with pytest.raises(TypeError):
        ctx.device("lamp", int)
    made = []
    assert ctx.resource("k", lambda: made.append(1) or "v") == "v"
    assert ctx.resource("k", lambda: made.append(1) or "w") == "v" and made == [1]


def test_a_skill_describes_a_call_from_its_own_templates():
    """Planners phrase calls through the skill (reports, progress), never by its name."""
    from pydantic import Field

    from omniact_sdk.actions import ActionType, Domain, SkillResult
    from omniact_sdk.skills import Skill, SkillParams

    class GoParams(SkillParams):
        place: str = Field(max_length=40)
        speed: str = "normal"

    class Go(Skill):
        """Drive somewhere."""
        name = "drive_to"
        action_type = ActionType.ACT
        domain = Domain.PHYSICAL
        Params = GoParams
        sentences = ("(go|drive) [over] to [the] {place} [quickly]|speed=fast", "(go|drive) [over] to [the] {place}")

        def execute(self, params, ctx):
            return SkillResult.success()

    class Look(Go):
        name = "look_at"
        action_type = ActionType.SENSE
        sentences = ()

    assert Go().describe({"place": "kitchen", "speed": "normal"}) == "go to the kitchen"
    assert Go().describe({"place": "kitchen", "speed": "fast"}) == "go to the kitchen"
    assert Look().describe({"place": "sofa", "speed": ""}) == "look at (sofa)"
    assert not Go().is_informational() and Look().is_informational()
    assert Go().label() == "the drive to"
