"""Planners that do not look at feedback: a fixed list of calls, and the
open-loop baseline (plan once with another planner, then replay blind)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Iterable, Optional, Union

from ..actions import PlannerStep, SkillCall, StepAnalysis

if TYPE_CHECKING:
    from .base import Planner, PlanningContext

CallLike = Union[SkillCall, dict[str, Any], list[Union[SkillCall, dict[str, Any]]]]


def _as_calls(step: CallLike) -> Union[SkillCall, list[SkillCall]]:
    if isinstance(step, list):
        return [_as_calls(c) for c in step]  # type: ignore[misc]
    if isinstance(step, SkillCall):
        return step
    data = dict(step)
    if "action" not in data and "name" in data:  # {"name": ..., "parameters": ...} also accepted
        data["action"] = data.pop("name")
    return SkillCall.model_validate(data)


class ScriptedPlanner:
    """Planner ``scripted``: emits ``calls`` one step each (an entry that is a
    list is one step of parallel calls), then ``next_step: null``.

    The calls are validated against the registry when first emitted, so a typo
    fails fast with the registry's error rather than at execution."""

    name = "scripted"

    def __init__(self, calls: Iterable[CallLike] = ()) -> None:
        self.steps = [_as_calls(c) for c in calls]
        self._index = 0

    def reset(self) -> None:
        self._index = 0

    def next_step(self, context: "PlanningContext") -> PlannerStep:
        if self._index >= len(self.steps):
            return PlannerStep(current_step_analysis=StepAnalysis(task_progress="script finished"), next_step=None)
        step = self.steps[self._index]
        self._index += 1
        calls = step if isinstance(step, list) else [step]
        numbered = [c.model_copy(update={"step_number": context.step_number}) for c in calls]
        out = PlannerStep(
            current_step_analysis=StepAnalysis(task_progress=f"script step {self._index} of {len(self.steps)}"),
            next_step=numbered if isinstance(step, list) else numbered[0])
        context.registry.validate_step(out.model_dump(mode="json"))
        return out


class OpenLoopPlanner:
    """Planner ``open_loop``: asks ``inner`` (default: the intent planner) for the
    whole plan once, assuming every step succeeds, then replays it without
    reading feedback: the paper's open-loop plan-once baseline."""

    name = "open_loop"

    def __init__(self, inner: Optional["Planner"] = None, *, max_steps: int = 64) -> None:
        if inner is None:
            from .intent import IntentPlanner

            inner = IntentPlanner()
        self.inner = inner
        self.max_steps = max_steps
        self._script: Optional[ScriptedPlanner] = None
        self._question: Optional[PlannerStep] = None
        self._request: Optional[str] = None

    def reset(self) -> None:
        self._script = None
        self._question = None
        self._request = None
        self.inner.reset()

    def next_step(self, context: "PlanningContext") -> PlannerStep:
        if self._script is None or context.request != self._request:
            from .dry_run import dry_run

            self.inner.reset()
            result = dry_run(self.inner, context.request, context.registry, world=context.world,
                             max_steps=self.max_steps, memory_context=context.memory_context)
            self._request = context.request
            self._question = result.question_step
            self._script = ScriptedPlanner(result.steps)
        if self._question is not None:
            return self._question
        return self._script.next_step(context)


def planner_factory(cls: Callable[..., Any]) -> Callable[..., Any]:
    return cls
