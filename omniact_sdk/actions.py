"""The shapes that cross the planner / executor boundary.

A planner emits a :class:`PlannerStep` (the OmniAct paper's JSON: analysis,
``next_step``, ``needs_human_input``, ``user_question``). The executor answers
each :class:`SkillCall` with a :class:`SkillResult` whose :class:`ResultCode` is
the deterministic verification signal for cyber actions.
"""

from __future__ import annotations

from enum import Enum
from typing import Any, Optional, Union

from pydantic import AliasChoices, BaseModel, ConfigDict, Field, field_validator


class ActionType(str, Enum):
    """The four kinds of action in the paper's action tables."""

    TALK = "talk"  # speak to the user or another agent
    TOOL = "tool"  # web/API tools, IoT devices, memory writes
    ACT = "act"  # continuous physical execution (arm, mobile base)
    SENSE = "sense"  # fresh observations


class Domain(str, Enum):
    """Where an action takes effect; decides how it is verified."""

    CYBER = "cyber"  # verified by a deterministic result code
    PHYSICAL = "physical"  # verified by the visual monitor


class ResultCode(str, Enum):
    """Deterministic outcome of one skill call."""

    OK = "OK"
    TIMEOUT = "TIMEOUT"  # no confirmation within the deadline
    MISMATCH = "MISMATCH"  # the device/tool reported a state other than the one asked for
    REJECTED = "REJECTED"  # refused: invalid value, safety limit, e-stop latched
    UNAVAILABLE = "UNAVAILABLE"  # device offline, broker or service unreachable
    NOT_FOUND = "NOT_FOUND"  # the named device, place, object or record does not exist
    INVALID = "INVALID"  # the call itself did not validate
    CANCELLED = "CANCELLED"  # cancelled by the caller
    PREEMPTED = "PREEMPTED"  # halted by a monitor verdict
    FAILED = "FAILED"  # ran to the end but did not achieve its goal
    ERROR = "ERROR"  # unexpected exception inside the skill

    @property
    def ok(self) -> bool:
        return self is ResultCode.OK


class SkillResult(BaseModel):
    """What a skill returns. ``data`` is skill-specific and JSON-serialisable."""

    model_config = ConfigDict(extra="forbid")

    code: ResultCode
    message: str = ""
    data: dict[str, Any] = Field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.code is ResultCode.OK

    @classmethod
    def success(cls, message: str = "", **data: Any) -> "SkillResult":
        return cls(code=ResultCode.OK, message=message, data=data)

    @classmethod
    def failure(cls, code: ResultCode, message: str, **data: Any) -> "SkillResult":
        if code is ResultCode.OK:
            raise ValueError("failure() needs a code other than OK")
        return cls(code=code, message=message, data=data)


class StepAnalysis(BaseModel):
    """The planner's own reasoning about the step (free text, never executed)."""

    model_config = ConfigDict(extra="allow")

    visual_state: str = ""
    task_progress: str = ""
    next_action_reasoning: str = ""


class SkillCall(BaseModel):
    """One routed action: which skill, on which agent, with which parameters."""

    model_config = ConfigDict(extra="forbid")

    step_number: int = Field(default=1, ge=0)
    agent: str = ""
    location: str = ""
    action: str = Field(min_length=1, max_length=128)
    action_type: Optional[ActionType] = None
    parameters: dict[str, Any] = Field(default_factory=dict)

    @field_validator("parameters", mode="before")
    @classmethod
    def _empty_parameters(cls, value: Any) -> Any:
        # The paper writes get_observation({}) and some models answer null.
        return {} if value is None else value


class PlannerStep(BaseModel):
    """One planner answer. ``next_step`` is one call, several independent calls
    (run concurrently), or ``None`` when the task is complete."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    current_step_analysis: StepAnalysis = Field(default_factory=StepAnalysis)
    next_step: Union[SkillCall, list[SkillCall], None] = None
    needs_human_input: bool = False
    # The paper's navigation prompt names this field human_question.
    user_question: Optional[str] = Field(
        default=None, validation_alias=AliasChoices("user_question", "human_question")
    )

    @property
    def calls(self) -> list[SkillCall]:
        if self.next_step is None:
            return []
        if isinstance(self.next_step, list):
            return list(self.next_step)
        return [self.next_step]

    @property
    def is_final(self) -> bool:
        return self.next_step is None and not self.needs_human_input


class CallOutcome(BaseModel):
    """Execution feedback for one call: the result code, plus for physical calls
    the monitor's verdict (the paper's visual-differencing JSON) and its
    ``state_update`` for the planner."""

    model_config = ConfigDict(extra="forbid")

    call: SkillCall
    result: SkillResult
    verdict: Optional[dict[str, Any]] = None
    state_update: str = ""
    frames: list[str] = Field(default_factory=list)  # references (paths) to before/during/after images

    @property
    def ok(self) -> bool:
        return self.result.ok


class StepFeedback(BaseModel):
    """What the executor hands back to the planner after one step."""

    model_config = ConfigDict(extra="forbid")

    step_number: int = 0
    outcomes: list[CallOutcome] = Field(default_factory=list)
    error: Optional[str] = None  # validation or executor-level failure, as text for the model

    @property
    def ok(self) -> bool:
        return self.error is None and all(o.ok for o in self.outcomes)
