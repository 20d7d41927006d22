"""What retrieval hands the planner: text under a token budget, and what is in it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

__all__ = ["MemoryContext", "Section"]


@dataclass(frozen=True)
class Section:
    name: str
    text: str
    tokens: int
    ids: tuple[str, ...] = ()


@dataclass(frozen=True)
class MemoryContext:
    """``text`` goes into the planner prompt; ``tokens`` is its count with the
    memory's token counter. ``included_ids`` name the records used
    (``event:12``, ``summary:3``, ``reflection:7``); ``dropped`` counts
    candidates left out for the budget."""

    text: str
    tokens: int
    strategy: str
    sections: dict[str, Section] = field(default_factory=dict)
    included_ids: tuple[str, ...] = ()
    budget_tokens: Optional[int] = None
    dropped: int = 0

    @property
    def over_budget(self) -> bool:
        """True for the unbounded baselines (raw, sliding window, turn summary) past the budget."""
        return self.budget_tokens is not None and self.tokens > self.budget_tokens

    def __str__(self) -> str:
        return self.text
