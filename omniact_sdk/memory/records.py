"""Rows of the memory store: raw events, episodic summaries, reflections."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Optional


class Category(str, Enum):
    """What a reflective preference or fact is; the paper's long-term keys, singular."""

    HARD_PREFERENCE = "hard_preference"
    SOFT_PREFERENCE = "soft_preference"
    CURRENT_NEED = "current_need"
    TIME_CONSTRAINT = "time_constraint"
    FORBIDDEN_ITEM = "forbidden_item"
    DECISION_RULE = "decision_rule"
    STABLE_PREFERENCE = "stable_user_preference"
    PRIORITY = "priority_order"
    FACT = "fact"

    @property
    def is_constraint(self) -> bool:
        """Constraints are always put in the planner context, relevant or not."""
        return self in _CONSTRAINTS

    @property
    def label(self) -> str:
        return self.value.replace("_", " ")

    @classmethod
    def parse(cls, value: Any) -> "Category":
        """Accept the enum, its value, the paper's plural key or a common synonym."""
        if isinstance(value, cls):
            return value
        text = str(value).strip().lower().replace("-", "_").replace(" ", "_")
        text = _SYNONYMS.get(text, text)
        if text.endswith("s") and text[:-1] in cls._value2member_map_:
            text = text[:-1]
        if text == "stable_user_preferences":
            text = "stable_user_preference"
        try:
            return cls(text)
        except ValueError:
            known = ", ".join(c.value for c in cls)
            raise ValueError(f"unknown memory category {value!r}; use one of: {known}") from None


_CONSTRAINTS = frozenset({Category.HARD_PREFERENCE, Category.FORBIDDEN_ITEM,
                          Category.TIME_CONSTRAINT, Category.CURRENT_NEED})

_SYNONYMS = {
    "preference": "soft_preference",
    "user_preference": "soft_preference",
    "constraint": "hard_preference",
    "hard_constraint": "hard_preference",
    "restriction": "hard_preference",
    "allergy": "forbidden_item",
    "forbidden": "forbidden_item",
    "need": "current_need",
    "schedule": "time_constraint",
    "rule": "decision_rule",
    "lesson": "decision_rule",
    "operational_fact": "fact",
    "facts": "fact",
    "priority": "priority_order",
}


class ReflectionKind(str, Enum):
    PRIOR = "prior"  # static: skill inventory, tool notes
    FAILURE = "failure"  # what failed, root cause, corrective strategy
    PREFERENCE = "preference"  # durable user preferences, constraints and facts


@dataclass
class EventRecord:
    """One recorded interaction event. ``text`` is the verbatim line (raw
    history), ``brief`` its turn-level compression; token counts are cached."""

    timestamp: float
    kind: str
    text: str
    brief: str
    tokens: int
    brief_tokens: int
    payload: dict[str, Any] = field(default_factory=dict)
    topic: str = ""
    id: int = 0


@dataclass
class SummaryRecord:
    """A closed episodic segment compressed into the paper's episodic keys."""

    start_event: int
    end_event: int
    start_ts: float
    end_ts: float
    trigger: str
    topic: str
    summary: dict[str, Any]
    text: str
    tokens: int
    created_at: float = field(default_factory=time.time)
    id: int = 0


@dataclass
class ReflectionRecord:
    """A reflective-memory item: a prior, a failure lesson or a preference."""

    kind: ReflectionKind
    content: str
    text: str
    tokens: int
    category: Optional[Category] = None
    scope: str = "user"
    source: str = ""
    source_event: Optional[int] = None
    data: dict[str, Any] = field(default_factory=dict)
    expires_at: Optional[float] = None
    active: bool = True
    created_at: float = field(default_factory=time.time)
    last_seen: Optional[float] = None
    supersedes: Optional[int] = None
    id: int = 0

    def live(self, now: float) -> bool:
        return self.active and (self.expires_at is None or self.expires_at > now)
