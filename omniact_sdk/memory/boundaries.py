"""Event-boundary detection: when the open episodic segment closes.

A segment closes *after* an event that ends a unit of work (a sub-task done,
the task declared complete, a failure, a visible state change) and *before*
an event that starts a new one (a topic change, an idle gap). A size limit
keeps any one summary's source bounded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from .events import Failure, Observation, PlannerStepEvent, SkillResultEvent, UserRequest
from .records import EventRecord
from .retrieval import terms

__all__ = ["BoundaryDetector", "OpenSegment"]


@dataclass
class OpenSegment:
    """The events since the last boundary, with their parsed forms."""

    records: list[EventRecord] = field(default_factory=list)
    events: list[Any] = field(default_factory=list)
    tokens: int = 0

    def add(self, record: EventRecord, event: Any) -> None:
        self.records.append(record)
        self.events.append(event)
        self.tokens += record.tokens

    def clear(self) -> None:
        self.records.clear()
        self.events.clear()
        self.tokens = 0

    def __len__(self) -> int:
        return len(self.records)

    @property
    def topic(self) -> str:
        for event in reversed(self.events):
            if event.topic:
                return event.topic
        return ""


@dataclass
class BoundaryDetector:
    """Thresholds of the boundary rules (all seconds / counts / tokens)."""

    idle_gap_s: float = 1800.0
    max_events: int = 12
    max_tokens: int = 2000
    #: a new request whose words overlap the segment's requests less than this starts a new topic
    topic_overlap: float = 0.15

    def before(self, segment: OpenSegment, event: Any, record: EventRecord) -> Optional[str]:
        """Why the open segment must close before ``event`` joins it, if it must."""
        if not segment.records:
            return None
        if event.timestamp - segment.records[-1].timestamp > self.idle_gap_s:
            return "idle_gap"
        if event.topic and segment.topic and event.topic != segment.topic:
            return "topic_change"
        if isinstance(event, UserRequest) and not event.topic and self._new_request_topic(segment, event):
            return "topic_change"
        if len(segment) >= self.max_events or segment.tokens + record.tokens > self.max_tokens:
            return "size_limit"
        return None

    def after(self, segment: OpenSegment, event: Any) -> Optional[str]:
        """Why the segment closes with ``event`` as its last one, if it does."""
        if isinstance(event, Failure):
            return "failure"
        if isinstance(event, SkillResultEvent):
            if not event.ok:
                return "failure"
            if event.subtask_done:
                return "subtask_done"
        if isinstance(event, PlannerStepEvent) and event.final:
            return "subtask_done"
        if isinstance(event, Observation) and event.state_change:
            return "state_change"
        return None

    def _new_request_topic(self, segment: OpenSegment, event: UserRequest) -> bool:
        previous = [e for e in segment.events if isinstance(e, UserRequest)]
        if not previous:
            return False
        new = terms(event.text)
        old = set().union(*(terms(e.text) for e in previous))
        if not new or not old:
            return False
        return len(new & old) / len(new | old) < self.topic_overlap
