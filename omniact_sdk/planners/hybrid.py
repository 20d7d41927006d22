"""The hybrid planner: the offline intent planner first, a model for what it
cannot understand (Home Assistant Assist's "prefer handling commands locally").

Per request, the local planner answers first. When that first answer is a
question (``needs_human_input`` before any call was made), the whole request is
handed to the fallback planner (normally ``llm``) and stays there until the
request changes; otherwise the local planner plans it to the end and the model
is never called. When the fallback fails (the model's output never validates,
the server is down or times out) the local planner's question is asked instead,
so a bad model ends in a question, never in a crash; a user reply to that
question goes back to the local planner, which asked it.
"""

from __future__ import annotations

import dataclasses
import logging
from typing import TYPE_CHECKING, Any, Mapping, Optional, Union

from ..actions import PlannerStep, StepAnalysis
from .errors import PlannerError

if TYPE_CHECKING:
    from .base import Planner, PlanningContext

log = logging.getLogger("omniact.planners.hybrid")

LOCAL, FALLBACK, FALLBACK_FAILED = "local", "fallback", "fallback_failed"


class HybridPlanner:
    """Planner ``hybrid``: ``local`` first, ``fallback`` when ``local`` asks at once.

    After each request ``route`` says who planned it: ``"local"``,
    ``"fallback"`` or ``"fallback_failed"`` (the fallback raised; the local
    question was asked); ``fallback_error`` holds what the fallback raised.
    ``handoffs`` counts the requests handed to the fallback.
    """

    name = "hybrid"

    def __init__(self, local: "Planner", fallback: "Planner") -> None:
        self.local = local
        self.fallback = fallback
        self.handoffs = 0
        self.reset()

    def reset(self) -> None:
        self.local.reset()
        self.fallback.reset()
        self._request: Optional[str] = None
        self.route: Optional[str] = None
        self.local_question: Optional[PlannerStep] = None
        self.fallback_error: Optional[BaseException] = None

    def next_step(self, context: "PlanningContext") -> PlannerStep:
        if context.request != self._request:
            self.reset()
            self._request = context.request
        if self.route is None:
            step = self.local.next_step(context)
            if not (step.needs_human_input and not context.history):
                self.route = LOCAL
                return step
            self.route = FALLBACK
            self.local_question = step
            self.handoffs += 1
            log.info("hybrid: the local planner asked (%s); handing the request to the fallback",
                     step.user_question)
            return self._fallback(context)
        if self.route == LOCAL:
            return self.local.next_step(context)
        if self.route == FALLBACK_FAILED:
            if str(context.extra.get("user_reply") or "").strip():
                self.route = LOCAL  # the answer to the local planner's own question
                return self.local.next_step(context)
            assert self.local_question is not None
            return self.local_question
        return self._fallback(context)

    def _fallback(self, context: "PlanningContext") -> PlannerStep:
        from ..models.errors import ModelError

        reply = str(context.extra.get("user_reply") or "").strip()
        if reply:  # the model planner reads no extra fields: put the answer beside the request
            context = dataclasses.replace(context, request=f"{context.request}\n(The user answered: {reply})")
        try:
            return self.fallback.next_step(context)
        except (PlannerError, ModelError) as exc:
            self.route = FALLBACK_FAILED
            self.fallback_error = exc
            log.warning("hybrid: the fallback planner failed (%s); asking the local planner's question", exc)
            assert self.local_question is not None
            if context.history:  # the fallback already acted: say where it stopped
                return PlannerStep(
                    current_step_analysis=StepAnalysis(task_progress=f"{len(context.history)} steps executed",
                                                       next_action_reasoning="the model planner failed"),
                    next_step=None, needs_human_input=True,
                    user_question=f"I could not work out the next step ({_short(exc)}). How should I go on?")
            return self.local_question


def _short(exc: BaseException, limit: int = 160) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


PlannerSpec = Union[None, Mapping[str, Any], "Planner"]


def make_hybrid_planner(local: PlannerSpec = None, fallback: PlannerSpec = None, *,
                        client: Any = None) -> HybridPlanner:
    """Factory for ``hybrid``: ``local`` is the intent planner's options (or a
    planner), ``fallback`` the ``llm`` planner's options (client and planner
    options mixed, as for ``llm``) or a planner; ``client`` is a ready model
    client for the fallback."""
    from .intent import IntentPlanner
    from .llm import make_llm_planner

    if local is None or isinstance(local, Mapping):
        try:
            local_planner: Any = IntentPlanner(**dict(local or {}))
        except TypeError as exc:
            raise PlannerError(f"planner 'hybrid': bad local option: {exc}") from None
    else:
        local_planner = local
    if fallback is None or isinstance(fallback, Mapping):
        fallback_planner: Any = make_llm_planner(client, **dict(fallback or {}))
    elif client is not None:
        raise PlannerError("planner 'hybrid': give either a fallback planner or a client, not both")
    else:
        fallback_planner = fallback
    for role, planner in (("local", local_planner), ("fallback", fallback_planner)):
        if not (callable(getattr(planner, "next_step", None)) and callable(getattr(planner, "reset", None))):
            raise PlannerError(f"planner 'hybrid': the {role} planner has no next_step()/reset()")
    return HybridPlanner(local_planner, fallback_planner)
