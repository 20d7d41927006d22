"""Typed interaction events the agent loop records into memory.

Each event carries an absolute timestamp (seconds since the epoch) and knows
how to render itself verbatim (raw history) and as a one-line turn summary.
"""

from __future__ import annotations

import json
import re
import time
from typing import TYPE_CHECKING, Annotated, Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, field_validator

from .records import Category

if TYPE_CHECKING:
    from ..actions import CallOutcome, PlannerStep

__all__ = [
    "Failure", "MemoryEvent", "Note", "Observation", "PlannerStepEvent", "Preference",
    "SkillResultEvent", "UserRequest", "fmt_time", "parse_event",
]

_SENTENCE = re.compile(r"(?<=[.!?])\s+")
# Words that mark a durable preference or constraint in what a user says.
PREFERENCE_CUE = re.compile(
    r"\b(allerg\w*|never|always|avoid|must(?:n't| not)?|can't|cannot|can not|don't|do not|"
    r"prefer\w*|hate|dislike|favou?rite|no more|from now on|remember|keep in mind|make sure|"
    r"only\b|instead|rather|wheelchair|diabet\w*|vegetarian|vegan|gluten|lactose|sugar-free|"
    # first-person wants and needs ("I'd love something flavored", "lately I want ...")
    r"like|likes|love|loves|want|wants|need|needs|craving|miss|misses|lately|these days|fine with|bored of)\b",
    re.IGNORECASE,
)


def fmt_time(ts: float) -> str:
    """Absolute UTC time at minute resolution, the form planners see."""
    return time.strftime("%Y-%m-%d %H:%M", time.gmtime(ts)) + "Z"


def _clip(text: str, limit: int) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1].rstrip() + "…"


def brief_text(text: str, limit: int = 160) -> str:
    """First sentence plus any sentence that states a preference (kept whole)."""
    sentences = [s for s in _SENTENCE.split(" ".join(text.split())) if s]
    if not sentences:
        return ""
    keep = [_clip(sentences[0], limit)]
    keep += [s for s in sentences[1:] if PREFERENCE_CUE.search(s)][:2]
    return " ".join(keep)


def _fmt_params(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={json.dumps(v, ensure_ascii=False)}" for k, v in params.items())


class _Event(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    timestamp: float = Field(default_factory=time.time, description="absolute time, seconds since the epoch")
    topic: str = Field(default="", max_length=200, description="the task or subject, if the caller knows it")

    def body(self) -> str:  # pragma: no cover - overridden
        raise NotImplementedError

    def render(self) -> str:
        """The verbatim line raw history shows."""
        return f"[{fmt_time(self.timestamp)}] {self.body()}"

    def brief(self) -> str:
        """The turn-level summary (each turn compressed on its own)."""
        return f"[{fmt_time(self.timestamp)}] {brief_text(self.body())}"

    def search_text(self) -> str:
        return self.body()


class UserRequest(_Event):
    """Something a person said or typed."""

    kind: Literal["user_request"] = "user_request"
    text: str = Field(min_length=1)
    speaker: str = "user"

    def body(self) -> str:
        return f"{self.speaker}: {self.text}"


class PlannerStepEvent(_Event):
    """What the planner decided in one step."""

    kind: Literal["planner_step"] = "planner_step"
    reasoning: str = ""
    actions: list[str] = Field(default_factory=list, description="calls as text: skill(param=value)")
    final: bool = Field(default=False, description="the planner declared the task complete")
    question: str = Field(default="", description="a question to the user, if it needs human input")

    @classmethod
    def from_step(cls, step: "PlannerStep", **kw: Any) -> "PlannerStepEvent":
        analysis = step.current_step_analysis
        reasoning = analysis.next_action_reasoning or analysis.task_progress
        actions = [f"{c.action}({_fmt_params(c.parameters)})" for c in step.calls]
        return cls(reasoning=reasoning, actions=actions, final=step.is_final,
                   question=step.user_question or "", **kw)

    def body(self) -> str:
        parts = ["planner:"]
        if self.reasoning:
            parts.append(self.reasoning)
        if self.actions:
            parts.append("-> " + "; ".join(self.actions))
        if self.final:
            parts.append("-> task complete")
        if self.question:
            parts.append(f"-> asks: {self.question}")
        return " ".join(parts)


class SkillResultEvent(_Event):
    """The result code of one executed skill call."""

    kind: Literal["skill_result"] = "skill_result"
    skill: str
    parameters: dict[str, Any] = Field(default_factory=dict)
    code: str = "OK"
    message: str = ""
    subtask_done: bool = Field(default=False, description="this call finished a sub-task")

    @field_validator("code", mode="before")
    @classmethod
    def _code(cls, v: Any) -> str:
        return str(getattr(v, "value", v)).upper()

    @property
    def ok(self) -> bool:
        return self.code == "OK"

    @classmethod
    def from_outcome(cls, outcome: "CallOutcome", **kw: Any) -> "SkillResultEvent":
        message = outcome.result.message
        if outcome.state_update:
            message = f"{message} ({outcome.state_update})" if message else outcome.state_update
        return cls(skill=outcome.call.action, parameters=dict(outcome.call.parameters),
                   code=outcome.result.code.value, message=message, **kw)

    def body(self) -> str:
        msg = f": {self.message}" if self.message else ""
        return f"{self.skill}({_fmt_params(self.parameters)}) -> {self.code}{msg}"

    def brief(self) -> str:
        return f"[{fmt_time(self.timestamp)}] {self.skill} -> {self.code}{': ' + _clip(self.message, 100) if self.message else ''}"


class Observation(_Event):
    """A perception or monitor verdict (text; frames stay in sensory memory)."""

    kind: Literal["observation"] = "observation"
    text: str = Field(min_length=1)
    source: str = ""
    state_change: bool = Field(default=False, description="the world visibly changed")
    verdict: Optional[dict[str, Any]] = None

    def body(self) -> str:
        src = f" ({self.source})" if self.source else ""
        return f"observation{src}: {self.text}"


class Failure(_Event):
    """A failed or preempted action, with the reflection the engine packaged."""

    kind: Literal["failure"] = "failure"
    what: str = Field(min_length=1)
    skill: str = ""
    parameters: dict[str, Any] = Field(default_factory=dict)
    root_cause: str = ""
    corrective_strategy: str = ""
    preempted: bool = False

    def lesson(self) -> str:
        parts = [self.what.rstrip(".")]
        if self.root_cause:
            parts.append(f"root cause: {self.root_cause.rstrip('.')}")
        if self.corrective_strategy:
            parts.append(f"next time: {self.corrective_strategy.rstrip('.')}")
        return "; ".join(parts)

    def body(self) -> str:
        tag = "preempted" if self.preempted else "failure"
        skill = f" in {self.skill}" if self.skill else ""
        return f"{tag}{skill}: {self.lesson()}"

    def brief(self) -> str:
        return f"[{fmt_time(self.timestamp)}] {self.body()}"


class Preference(_Event):
    """A durable preference, constraint or fact (what ``store_memory`` records)."""

    kind: Literal["preference"] = "preference"
    content: str = Field(min_length=1, max_length=2000)
    category: Category = Category.SOFT_PREFERENCE
    scope: str = "user"
    source: str = Field(default="", description="who stated it or which skill stored it")
    expires_at: Optional[float] = None

    @field_validator("category", mode="before")
    @classmethod
    def _category(cls, v: Any) -> Category:
        return Category.parse(v)

    def body(self) -> str:
        return f"remembered {self.category.label} ({self.scope}): {self.content}"

    def brief(self) -> str:
        return f"[{fmt_time(self.timestamp)}] {self.body()}"


class Note(_Event):
    """Anything else worth logging: ambient logs, status checks, reports."""

    kind: Literal["note"] = "note"
    text: str = Field(min_length=1)
    source: str = ""

    def body(self) -> str:
        src = f" ({self.source})" if self.source else ""
        return f"note{src}: {self.text}"


MemoryEvent = Annotated[
    Union[UserRequest, PlannerStepEvent, SkillResultEvent, Observation, Failure, Preference, Note],
    Field(discriminator="kind"),
]
_ADAPTER: TypeAdapter[Any] = TypeAdapter(MemoryEvent)


def parse_event(data: Union[dict[str, Any], str]) -> Any:
    """An event from its JSON form (``kind`` selects the type)."""
    if isinstance(data, str):
        return _ADAPTER.validate_json(data)
    return _ADAPTER.validate_python(data)
