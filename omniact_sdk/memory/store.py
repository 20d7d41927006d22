"""The memory store contract and the in-memory store (tests, ephemeral runs).

A store keeps three append-mostly tables (events, episodic summaries,
reflections) plus a small key/value table. Writes made inside
``with store.transaction():`` are all kept or all lost.
"""

from __future__ import annotations

import copy
import threading
from contextlib import contextmanager
from dataclasses import replace
from typing import Any, Iterator, Optional, Protocol, runtime_checkable

from ..errors import OmniActError
from .records import EventRecord, ReflectionRecord, SummaryRecord

__all__ = ["InMemoryStore", "MemoryStore", "MemoryStoreError", "MemoryStoreCorruptError",
           "MemoryStoreVersionError"]


class MemoryStoreError(OmniActError):
    """The memory store cannot be opened or written."""


class MemoryStoreCorruptError(MemoryStoreError):
    """The file is not a readable omniact memory store (it is left untouched)."""


class MemoryStoreVersionError(MemoryStoreError):
    """The file was written by a newer omniact-sdk (it is left untouched)."""


@runtime_checkable
class MemoryStore(Protocol):
    def add_event(self, record: EventRecord) -> int: ...

    def add_summary(self, record: SummaryRecord) -> int: ...

    def add_reflection(self, record: ReflectionRecord) -> int: ...

    def update_reflection(self, id: int, *, active: Optional[bool] = None,
                          last_seen: Optional[float] = None) -> None: ...

    def events(self, *, after_id: int = 0, limit: Optional[int] = None) -> list[EventRecord]: ...

    def last_events(self, n: int) -> list[EventRecord]: ...

    def summaries(self, *, after_id: int = 0) -> list[SummaryRecord]: ...

    def reflections(self, *, active_only: bool = True) -> list[ReflectionRecord]: ...

    def get_meta(self, key: str) -> Optional[str]: ...

    def set_meta(self, key: str, value: str) -> None: ...

    def counts(self) -> dict[str, int]: ...

    def transaction(self) -> Any: ...

    def close(self) -> None: ...


class InMemoryStore:
    """A store in process memory with the same transaction semantics."""

    def __init__(self) -> None:
        self._events: list[EventRecord] = []
        self._summaries: list[SummaryRecord] = []
        self._reflections: list[ReflectionRecord] = []
        self._meta: dict[str, str] = {}
        self._lock = threading.RLock()
        self._depth = 0
        self._snapshot: Optional[tuple[Any, ...]] = None
        self.closed = False

    @contextmanager
    def transaction(self) -> Iterator[None]:
        with self._lock:
            self._check()
            if self._depth == 0:
                self._snapshot = (list(self._events), list(self._summaries),
                                  copy.deepcopy(self._reflections), dict(self._meta))
            self._depth += 1
            try:
                yield
            except BaseException:
                self._depth -= 1
                if self._depth == 0 and self._snapshot is not None:
                    self._events, self._summaries, self._reflections, self._meta = self._snapshot
                    self._snapshot = None
                raise
            self._depth -= 1
            if self._depth == 0:
                self._snapshot = None

    def _check(self) -> None:
        if self.closed:
            raise MemoryStoreError("the memory store is closed")

    def add_event(self, record: EventRecord) -> int:
        with self.transaction():
            rec = replace(record, id=len(self._events) + 1)
            self._events.append(rec)
            return rec.id

    def add_summary(self, record: SummaryRecord) -> int:
        with self.transaction():
            rec = replace(record, id=len(self._summaries) + 1)
            self._summaries.append(rec)
            return rec.id

    def add_reflection(self, record: ReflectionRecord) -> int:
        with self.transaction():
            rec = replace(record, id=len(self._reflections) + 1)
            self._reflections.append(rec)
            return rec.id

    def update_reflection(self, id: int, *, active: Optional[bool] = None,
                          last_seen: Optional[float] = None) -> None:
        with self.transaction():
            rec = self._reflections[id - 1]
            if active is not None:
                rec.active = active
            if last_seen is not None:
                rec.last_seen = last_seen

    def events(self, *, after_id: int = 0, limit: Optional[int] = None) -> list[EventRecord]:
        with self._lock:
            out = self._events[after_id:]
            return list(out if limit is None else out[:limit])

    def last_events(self, n: int) -> list[EventRecord]:
        with self._lock:
            return list(self._events[-n:]) if n > 0 else []

    def summaries(self, *, after_id: int = 0) -> list[SummaryRecord]:
        with self._lock:
            return list(self._summaries[after_id:])

    def reflections(self, *, active_only: bool = True) -> list[ReflectionRecord]:
        with self._lock:
            return [copy.copy(r) for r in self._reflections if r.active or not active_only]

    def get_meta(self, key: str) -> Optional[str]:
        with self._lock:
            return self._meta.get(key)

    def set_meta(self, key: str, value: str) -> None:
        with self.transaction():
            self._meta[key] = value

    def counts(self) -> dict[str, int]:
        with self._lock:
            return {"events": len(self._events), "summaries": len(self._summaries),
                    "reflections": len(self._reflections)}

    def close(self) -> None:
        self.closed = True
