"""The paper's visual-differencing verdict (appendix "Visual Differencing
Prompt") as a validated model, and the parser that turns a model's text into it."""

from __future__ import annotations

import json
import re
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

__all__ = ["MovedObject", "Verdict", "VerdictParseError", "parse_verdict"]

#: The keys of the paper's schema, in its order.
VERDICT_KEYS = (
    "observed_changes", "objects_moved_or_removed", "objects_remaining", "gripper_or_arm_state",
    "scene_change_notes", "action_context_used", "contradicts_requested_action", "state_update", "confidence",
)


class MovedObject(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    object: str = Field(min_length=1, max_length=200)
    from_: str = Field(default="unknown", alias="from", max_length=200)
    to: str = Field(default="unknown", max_length=200)
    evidence: str = Field(default="", max_length=1000)


class Verdict(BaseModel):
    """What a monitor saw between the before, during and after frames."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    observed_changes: list[str] = Field(default_factory=list)
    objects_moved_or_removed: list[MovedObject] = Field(default_factory=list)
    objects_remaining: list[str] = Field(default_factory=list)
    gripper_or_arm_state: str = "unknown"
    scene_change_notes: list[str] = Field(default_factory=list)
    action_context_used: bool = False
    contradicts_requested_action: bool = False
    state_update: str = Field(default="", max_length=4000)
    confidence: Literal["low", "medium", "high"] = "low"

    @field_validator("observed_changes", "objects_remaining", "scene_change_notes", mode="before")
    @classmethod
    def _listify(cls, value: Any) -> Any:
        # Small models answer a bare string where the schema says a list.
        if isinstance(value, str):
            return [value] if value.strip() else []
        return value

    @field_validator("confidence", mode="before")
    @classmethod
    def _lower(cls, value: Any) -> Any:
        return value.strip().lower() if isinstance(value, str) else value

    def as_dict(self) -> dict[str, Any]:
        return self.model_dump(by_alias=True)


class VerdictParseError(ValueError):
    """A model's answer is not a verdict; ``text`` is what it said."""

    def __init__(self, message: str, text: str = "") -> None:
        super().__init__(message)
        self.text = text


_FENCE = re.compile(r"^```(?:json)?\s*(.*?)\s*```$", re.DOTALL)


def parse_verdict(text: str) -> Verdict:
    """Decode and validate a model's answer (JSON, optionally in a code fence)."""
    body = text.strip()
    fenced = _FENCE.match(body)
    if fenced:
        body = fenced.group(1)
    if not body.startswith("{"):
        start, end = body.find("{"), body.rfind("}")
        if start < 0 or end <= start:
            raise VerdictParseError(f"the answer holds no JSON object: {text[:200]!r}", text)
        body = body[start:end + 1]
    try:
        data = json.loads(body)
    except ValueError as exc:
        raise VerdictParseError(f"the answer is not valid JSON ({exc}): {text[:200]!r}", text) from None
    if not isinstance(data, dict):
        raise VerdictParseError(f"expected a JSON object, got {type(data).__name__}", text)
    try:
        return Verdict.model_validate(data)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}"
                             for e in exc.errors(include_url=False)[:8])
        raise VerdictParseError(f"the JSON does not match the verdict schema: {problems}", text) from None
