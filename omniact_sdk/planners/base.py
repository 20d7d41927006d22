"""The planner contract. Planners are registered by name through
``omniact_register_planners``; the agent loop calls :meth:`Planner.next_step`
once per round with everything the planner may use."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional, Protocol, runtime_checkable

if TYPE_CHECKING:
    from ..actions import PlannerStep, StepFeedback
    from ..hal.camera import Frame
    from ..skills import SkillRegistry


@dataclass
class PlanningContext:
    """Inputs of one planning round.

    ``memory_context`` is the text assembled by memory retrieval under its
    token budget; ``history`` holds the feedback of earlier steps of this task
    (attempted commands, not guaranteed state changes); ``world`` describes
    what the deployment knows by name (devices, places, objects) for grounding.
    """

    request: str
    registry: "SkillRegistry"
    memory_context: str = ""
    observation: Optional["Frame"] = None
    history: list["StepFeedback"] = field(default_factory=list)
    world: dict[str, list[str]] = field(default_factory=dict)
    step_number: int = 1
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def last_feedback(self) -> Optional["StepFeedback"]:
        return self.history[-1] if self.history else None


@runtime_checkable
class Planner(Protocol):
    """Produces one :class:`~omniact_sdk.actions.PlannerStep` per call.

    ``next_step=None`` ends the task; ``needs_human_input`` asks the user."""

    name: str

    def next_step(self, context: PlanningContext) -> "PlannerStep": ...

    def reset(self) -> None:
        """Forget per-task state before a new request."""
        ...
