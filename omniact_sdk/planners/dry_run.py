"""Run a planner without executing anything: every call is answered with OK
(and no data), so the output is the plan the planner would follow if every
step succeeded. Used by ``omniact plan`` and the open-loop baseline."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence

from ..actions import CallOutcome, PlannerStep, SkillCall, SkillResult, StepFeedback
from .base import PlanningContext
from .errors import PlannerError

if TYPE_CHECKING:
    from ..skills import SkillRegistry
    from .base import Planner

DRY_RUN_MESSAGE = ""  # no text: the report must not present a dry run as an observation


@dataclass
class DryRunResult:
    steps: list[list[SkillCall]] = field(default_factory=list)
    question: Optional[str] = None
    question_step: Optional[PlannerStep] = None

    @property
    def calls(self) -> list[SkillCall]:
        return [c for step in self.steps for c in step]

    def as_json(self) -> list[dict[str, Any]]:
        return [{"action": c.action, "parameters": dict(c.parameters)} for c in self.calls]


def dry_run(planner: "Planner", request: str, registry: "SkillRegistry", *,
            world: Optional[Mapping[str, Sequence[str]]] = None, max_steps: int = 64,
            memory_context: str = "") -> DryRunResult:
    """Plan ``request`` to the end assuming success; stop at a question."""
    ctx = PlanningContext(request=request, registry=registry, world={k: list(v) for k, v in (world or {}).items()},
                          memory_context=memory_context)
    result = DryRunResult()
    for number in range(1, max_steps + 1):
        ctx.step_number = number
        step = planner.next_step(ctx)
        if step.needs_human_input:
            result.question = step.user_question or "the planner needs more information"
            result.question_step = step
            return result
        if step.next_step is None:
            return result
        calls = step.calls
        registry.validate_step(step.model_dump(mode="json"))
        result.steps.append(calls)
        ctx.history.append(StepFeedback(step_number=number, outcomes=[
            CallOutcome(call=c, result=SkillResult.success(DRY_RUN_MESSAGE)) for c in calls]))
    raise PlannerError(f"the planner did not finish within {max_steps} steps; "
                       "it may be looping (raise max_steps if the task is really that long)")
