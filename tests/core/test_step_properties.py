"""Property tests: random and adversarial planner output never crashes step
validation and never lets an invalid call reach a skill."""

from __future__ import annotations

import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from omniact_sdk.actions import ActionType, Domain, SkillResult
from omniact_sdk.skills import Skill, SkillParams, SkillRegistry
from omniact_sdk.validation import StepValidationError

from pydantic import Field
from typing import Literal


class P(SkillParams):
    device: str = Field(max_length=64)
    action: Literal["on", "off"]
    brightness: int = Field(default=50, ge=0, le=100)


class Tripwire(Skill):
    """Fails the test if anything ever executes it."""

    name = "control_light"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = P

    def execute(self, params, ctx):  # pragma: no cover
        raise AssertionError("validation must never execute a skill")


REGISTRY = SkillRegistry()
REGISTRY.register(Tripwire())

json_leaf = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True),
                      st.text(max_size=50))
json_value = st.recursive(json_leaf, lambda c: st.one_of(st.lists(c, max_size=5),
                                                         st.dictionaries(st.text(max_size=10), c, max_size=5)),
                          max_leaves=30)
call = st.fixed_dictionaries(
    {"action": st.one_of(st.sampled_from(["control_light", "control_AC", "", "x" * 500]), st.text(max_size=30),
                         json_value)},
    optional={
        "parameters": st.one_of(
            json_value,
            st.fixed_dictionaries({}, optional={"device": json_value, "action": json_value,
                                                "brightness": json_value, "extra": json_value}),
        ),
        "action_type": st.one_of(st.sampled_from(["talk", "tool", "act", "sense", "TOOL"]), json_value),
        "step_number": json_value,
        "agent": json_value,
    },
)
step = st.fixed_dictionaries(
    {},
    optional={
        "next_step": st.one_of(st.none(), call, st.lists(call, max_size=10), json_value),
        "needs_human_input": json_value,
        "user_question": json_value,
        "current_step_analysis": json_value,
        "junk": json_value,
    },
)


def _check(raw):
    try:
        validated = REGISTRY.validate_step(raw)
    except StepValidationError as exc:
        assert exc.issues and isinstance(exc.feedback(), str)
        assert len(exc.feedback()) < 20_000  # errors stay readable whatever the input
        return
    for bound in validated.calls:  # what passed must be fully valid
        assert isinstance(bound.params, P)
        assert bound.params.action in ("on", "off") and 0 <= bound.params.brightness <= 100


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(step)
def test_structured_garbage(raw):
    _check(raw)
    _check(json.dumps(raw, allow_nan=True))


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(max_size=300), st.binary(max_size=300), json_value))
def test_arbitrary_text_and_values(raw):
    _check(raw)


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=1, max_value=5000), st.sampled_from(["[", "{\"a\":"]))
def test_deep_nesting(depth, opener):
    closer = "]" if opener == "[" else "}"
    _check(opener * depth + "1" + closer * depth)
    nested = 1
    for _ in range(min(depth, 900)):
        nested = {"a": nested}
    _check({"next_step": {"action": "control_light", "parameters": {"device": nested, "action": "on"}}})


@settings(max_examples=20, deadline=None)
@given(st.integers(min_value=60_000, max_value=200_000))
def test_huge_strings(size):
    _check(json.dumps({"next_step": {"action": "control_light",
                                     "parameters": {"device": "x" * size, "action": "on"}}}))
    _check({"next_step": {"action": "control_light", "parameters": {"device": "x" * size, "action": "on"}}})
