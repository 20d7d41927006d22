"""The agent loop of the paper (Algorithm: request -> memory context -> planner
step -> validation -> executor -> verification feedback -> memory -> next step).

It stops when the planner returns ``next_step: null``, asks the user a
question, the step limit is reached, or an emergency stop latches. Every step
is traced to a run folder (see :mod:`omniact_sdk.trace`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Optional, Protocol

from .actions import CallOutcome, PlannerStep, ResultCode, SkillResult, StepFeedback
from .planners.base import PlanningContext
from .validation import StepValidationError, ValidatedStep

if TYPE_CHECKING:
    from .memory import HierarchicalMemory
    from .runtime import Runtime
    from .trace import RunTrace

log = logging.getLogger("omniact.agent")

__all__ = ["Agent", "AgentEvent", "RunResult", "StepExecutor"]


class StepExecutor(Protocol):
    """What the loop needs from the execution engine (``omniact_sdk.engine.Executor``).
    An ``estop`` attribute with a ``latched`` flag, if present, ends the loop."""

    def execute(self, step: ValidatedStep) -> StepFeedback: ...


def _estopped(executor: Any) -> bool:
    return bool(getattr(getattr(executor, "estop", None), "latched", False))


@dataclass
class AgentEvent:
    """Live progress for a terminal or UI: ``kind`` is one of ``request``,
    ``plan``, ``invalid``, ``call``, ``result``, ``question``, ``refused``,
    ``adjusted`` (a banned modifier left out of a call), ``done``."""

    kind: str
    step_number: int
    text: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class RunResult:
    request: str
    outcome: str  # done | failed | step_limit | needs_human | estop | error
    final_report: Optional[str]
    steps: int
    question: Optional[str] = None
    history: list[StepFeedback] = field(default_factory=list)
    run_dir: Optional[str] = None
    error: Optional[str] = None

    @property
    def spoken(self) -> list[str]:
        """Everything the agent said, in order (the ``speak`` calls that succeeded)."""
        return [o.result.data.get("message") or str(o.call.parameters.get("message", ""))
                for fb in self.history for o in fb.outcomes if o.call.action == "speak" and o.ok]


class Agent:
    def __init__(self, runtime: "Runtime", planner: Any, executor: StepExecutor, *,
                 memory: Optional["HierarchicalMemory"] = None, max_steps: int = 30,
                 max_invalid: int = 3, on_event: Optional[Callable[[AgentEvent], None]] = None,
                 clock: Optional[Callable[[], Any]] = None) -> None:
        self.runtime = runtime
        self.planner = planner
        self.executor = executor
        self.memory = memory
        self.max_steps = max_steps
        self.max_invalid = max_invalid
        self.on_event = on_event or (lambda event: None)
        self._rules_key: Any = None
        self._rules: Any = None
        self.clock = clock  # local time for rules with a time of day ("no music after 22:00"); default: now

    # -- memory helpers ----------------------------------------------------------
    def _record(self, event: Any) -> None:
        if self.memory is not None:
            self.memory.record(event)

    def _memory_context(self, request: str) -> tuple[str, int]:
        if self.memory is None:
            return "", 0
        ctx = self.memory.context(request)
        return ctx.text, ctx.tokens

    def _guard(self, registry: Any, world: dict[str, list[str]]) -> Any:
        """The constraint guard over the user's standing instructions in memory, or None."""
        if self.memory is None:
            return None
        from .memory.records import ReflectionKind

        sentences = tuple(r.content for r in self.memory.reflections(ReflectionKind.PREFERENCE))
        if not sentences:
            return None
        key = (sentences, id(registry))
        if self._rules_key != key:
            from .planners.rule_reading import similarity
            from .planners.rules import ConstraintGuard, compile_rules

            parser = self._rule_parser(registry, world)
            self._rules_key = key
            reader = getattr(self.memory, "reader", None)  # memory's own reader of durable statements
            self._rules = (ConstraintGuard(compile_rules(sentences, parser, reader=reader), clock=self.clock,
                                           similar=similarity(parser))
                           if parser is not None else None)
        return self._rules

    def _rule_parser(self, registry: Any, world: dict[str, list[str]]) -> Any:
        make = getattr(self.planner, "semantic", None)  # the intent planner's own parser, when it has one
        if callable(make):
            parser = make(registry, world)
            if parser is not None:
                return parser
        try:
            from .nlu.encoder import default_encoder
            from .planners.intent.semantic import SemanticParser

            return SemanticParser(registry, world, default_encoder())
        except ImportError:  # no NumPy: rules stay text in the memory context
            return None

    def _apply_guard(self, step: PlannerStep, guard: Any, number: int) -> tuple[PlannerStep, Optional[StepFeedback]]:
        """Defaults from memory filled in; a call against a prohibition is refused, not run."""
        if guard is None or step.next_step is None:
            return step, None
        calls, refused = [], []
        for call in step.calls:
            verdict = guard.check(call)
            if verdict.refused_by is not None:
                refused.append(verdict)
            for rule in verdict.dropped_by:  # run without what the user banned ("the fan on high")
                self.on_event(AgentEvent("adjusted", number, f"{call.action}: without "
                                         f"{', '.join(rule.drops)}, as you told me (\"{rule.text}\")"))
            calls.append(verdict.call)
        if refused:
            outcomes = [CallOutcome(call=v.call, result=SkillResult.failure(ResultCode.REJECTED, v.message,
                                                                              rule=v.refused_by.text))
                        for v in refused]
            for v in refused:
                self.on_event(AgentEvent("refused", number, f"{v.call.action}: {v.message}"))
            return step, StepFeedback(step_number=number, outcomes=outcomes)
        changed = step.model_copy(update={"next_step": calls if isinstance(step.next_step, list) else calls[0]})
        return changed, None

    def _observation(self) -> Any:
        if self.memory is None:
            return None
        sensory = self.memory.sensory
        for camera in sensory.cameras():
            frame = sensory.latest(camera)
            if frame is not None:
                return frame
        return None

    # -- one call from outside the loop -------------------------------------------
    def call(self, action: str, parameters: Optional[dict[str, Any]] = None) -> StepFeedback:
        """One skill call that a client other than the planner chose (an MCP
        client through ``omniact mcp serve``), through the same gates as a
        planner's: the user's standing rules in memory, strict validation, the
        executor (monitor, e-stop, time limits) and memory. Invalid input comes
        back as ``StepFeedback.error``, never as an exception."""
        from .actions import SkillCall
        from .memory.events import SkillResultEvent

        registry = self.runtime.registry
        world = self.runtime.world_names()
        try:
            step = PlannerStep(next_step=SkillCall(action=action, parameters=dict(parameters or {})))
        except ValueError as exc:
            return StepFeedback(step_number=1, error=str(exc))
        step, refusal = self._apply_guard(step, self._guard(registry, world), 1)
        if refusal is not None:
            feedback = refusal
        else:
            try:
                validated = registry.validate_step(step.model_dump(mode="json", by_alias=False))
            except StepValidationError as exc:
                return StepFeedback(step_number=1, error=exc.feedback())
            feedback = self.executor.execute(validated)
        for outcome in feedback.outcomes:
            self._record(SkillResultEvent.from_outcome(outcome))
        return feedback

    # -- the loop ---------------------------------------------------------------
    def handle(self, request: str, *, trace: Optional["RunTrace"] = None) -> RunResult:
        from .memory.events import PlannerStepEvent, SkillResultEvent, UserRequest

        request = request.strip()
        if not request:
            raise ValueError("the request is empty")
        self.planner.reset()
        self._record(UserRequest(text=request))
        self.on_event(AgentEvent("request", 0, request))
        registry = self.runtime.registry
        world = self.runtime.world_names()
        history: list[StepFeedback] = []
        invalid = 0
        guard = self._guard(registry, world)
        result = RunResult(request=request, outcome="step_limit", final_report=None, steps=0, history=history)
        try:
            for number in range(1, self.max_steps + 1):
                if _estopped(self.executor):
                    result.outcome = "estop"
                    break
                t0 = time.time()
                memory_text, memory_tokens = self._memory_context(request)
                context = PlanningContext(request=request, registry=registry, memory_context=memory_text,
                                          observation=self._observation(), history=history, world=world,
                                          step_number=number,
                                          extra={"standing": guard.standing, "routine": guard.routine}
                                          if guard is not None else {})
                step: PlannerStep = self.planner.next_step(context)
                self._record(PlannerStepEvent.from_step(step))
                result.steps = number
                if _estopped(self.executor):  # stopped while the planner thought: run nothing of it
                    result.outcome = "estop"
                    if trace is not None:
                        trace.step(step_number=number, t_start=t0, memory_tokens=memory_tokens,
                                   planner_step=step, feedback=None)
                    break
                if step.needs_human_input:
                    result.outcome, result.question = "needs_human", step.user_question
                    self.on_event(AgentEvent("question", number, step.user_question or ""))
                    if trace is not None:
                        trace.step(step_number=number, t_start=t0, memory_tokens=memory_tokens,
                                   planner_step=step, feedback=None)
                    break
                if step.next_step is None:
                    result.outcome = "done"
                    if trace is not None:
                        trace.step(step_number=number, t_start=t0, memory_tokens=memory_tokens,
                                   planner_step=step, feedback=None)
                    break
                step, refusal = self._apply_guard(step, guard, number)
                if refusal is not None:
                    history.append(refusal)
                    for outcome in refusal.outcomes:
                        self._record(SkillResultEvent.from_outcome(outcome))
                    if trace is not None:
                        trace.step(step_number=number, t_start=t0, memory_tokens=memory_tokens,
                                   planner_step=step, feedback=refusal)
                    continue
                try:
                    validated = registry.validate_step(step.model_dump(mode="json", by_alias=False))
                except StepValidationError as exc:
                    invalid += 1
                    feedback = StepFeedback(step_number=number, error=exc.feedback())
                    history.append(feedback)
                    self.on_event(AgentEvent("invalid", number, exc.feedback()))
                    if trace is not None:
                        trace.step(step_number=number, t_start=t0, memory_tokens=memory_tokens,
                                   planner_step=step, feedback=feedback, validation_error=exc.feedback())
                    if invalid >= self.max_invalid:
                        result.outcome, result.error = "error", f"{invalid} invalid steps in a row"
                        break
                    continue
                invalid = 0
                for bound in validated.calls:
                    self.on_event(AgentEvent("call", number, f"{bound.name}({_fmt(bound.call.parameters)})",
                                             {"action": bound.name, "parameters": dict(bound.call.parameters)}))
                feedback = self.executor.execute(validated)
                feedback.step_number = number
                history.append(feedback)
                for outcome in feedback.outcomes:
                    self._record(SkillResultEvent.from_outcome(outcome))
                    text = f"{outcome.call.action}: {outcome.result.code.value}"
                    if outcome.state_update:
                        text += f" - {outcome.state_update}"
                    elif outcome.result.message:
                        text += f" - {outcome.result.message}"
                    self.on_event(AgentEvent("result", number, text, {"code": outcome.result.code.value,
                                                                      "action": outcome.call.action}))
                if trace is not None:
                    trace.step(step_number=number, t_start=t0, memory_tokens=memory_tokens,
                               planner_step=step, feedback=feedback)
        except Exception as exc:  # the run ends with a trace, not a traceback
            log.exception("agent loop failed")
            result.outcome, result.error = "error", f"{type(exc).__name__}: {exc}"
        if result.outcome == "done":
            failed = unrecovered_failures(history)
            if failed:  # the planner stopped, but not everything it tried worked
                result.outcome = "failed"
                result.error = "not done: " + "; ".join(failed)
        spoken = result.spoken
        result.final_report = spoken[-1] if spoken else None
        self.on_event(AgentEvent("done", result.steps, result.outcome,
                                 {"final_report": result.final_report, "error": result.error}))
        if trace is not None:
            trace.finish(result.outcome, result.final_report)
            result.run_dir = str(trace.dir)
        return result


def unrecovered_failures(history: list[StepFeedback]) -> list[str]:
    """The calls whose action failed and never succeeded later in the run
    (``"pick_and_place: TIMEOUT"``). A call the user's own rules refused is not
    a failure: that refusal is what the user asked for."""
    last: dict[str, CallOutcome] = {}
    for feedback in history:
        for o in feedback.outcomes:
            if o.result.code is ResultCode.REJECTED and "rule" in o.result.data:
                continue
            last[o.call.action] = o
    return [f"{a}: {o.result.code.value}" for a, o in last.items() if not o.ok]


def _fmt(params: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in params.items())
