"""The hierarchical memory the agent loop talks to.

``record(event)`` appends to the episodic log, stores preferences and failure
lessons in reflective memory at once, and closes + compresses the open
segment at event boundaries. ``context(request)`` assembles the planner's
memory context with the chosen strategy under the token budget.

One process writes a store through one ``HierarchicalMemory`` (it keeps an
in-process index of summaries and reflections, loaded at start).
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any, Callable, Iterable, Optional, Union

from .boundaries import BoundaryDetector, OpenSegment
from .compressor import Compressor, ReflectionDraft, StructuredCompressor
from .context import MemoryContext
from .events import Failure, Preference, fmt_time, parse_event
from .records import Category, EventRecord, ReflectionKind, ReflectionRecord, SummaryRecord
from .retrieval import LexicalIndex, terms
from .sensory import SensoryBuffer
from .store import InMemoryStore, MemoryStore
from .strategies import STRATEGIES, Item, MemoryView
from .tokens import TokenCounter, default_counter

if TYPE_CHECKING:
    from ..plugins import PluginHost
    from ..skills import Skill

__all__ = ["HierarchicalMemory", "open_memory"]

log = logging.getLogger("omniact.memory")


def _norm(text: str) -> str:
    return " ".join(text.lower().split()).rstrip(".!")


class HierarchicalMemory:
    """Sensory, episodic and reflective memory over one store.

    :param store: a :class:`~omniact_sdk.memory.store.MemoryStore` (default: in memory)
    :param strategy: default context strategy, one of :data:`STRATEGIES`
    :param budget_tokens: hard budget of ``context()`` for ``episodic`` and ``full``
    :param token_counter: counts planner tokens (default: the estimator)
    :param compressor: closes segments into summaries (default: model-free)
    :param boundaries: event-boundary rules
    :param sensory: the frame FIFO (default: 64 frames per camera)
    """

    def __init__(
        self,
        store: Optional[MemoryStore] = None,
        *,
        strategy: str = "full",
        budget_tokens: int = 4000,
        token_counter: Optional[TokenCounter] = None,
        compressor: Optional[Compressor] = None,
        boundaries: Optional[BoundaryDetector] = None,
        sensory: Optional[SensoryBuffer] = None,
        window: int = 10,
        recent_events: int = 40,
        clock: Callable[[], float] = time.time,
    ) -> None:
        self._check_strategy(strategy)
        if budget_tokens < 64:
            raise ValueError("budget_tokens must be at least 64")
        self.store: MemoryStore = store if store is not None else InMemoryStore()
        self.strategy = strategy
        self.budget_tokens = budget_tokens
        self.counter = token_counter or default_counter()
        self.compressor: Compressor = compressor or StructuredCompressor()
        self.boundaries = boundaries or BoundaryDetector()
        self.sensory = sensory or SensoryBuffer()
        self.window = window
        self._clock = clock
        self._lock = threading.RLock()
        self._recent: deque[EventRecord] = deque(maxlen=max(recent_events, window))
        self._load()

    # -- loading -------------------------------------------------------------
    def _load(self) -> None:
        self._index = LexicalIndex()
        self._summaries: list[Item] = []
        self._reflections: dict[int, Item] = {}
        self._reflection_records: dict[int, ReflectionRecord] = {}
        self._keys: dict[tuple[str, str, str], int] = {}
        self._all_events: Optional[list[EventRecord]] = None
        last_end = 0
        for s in self.store.summaries():
            self._add_summary_item(s)
            last_end = max(last_end, s.end_event)
        for r in self.store.reflections(active_only=True):
            self._add_reflection_item(r)
        self._open = OpenSegment()
        for rec in self.store.events(after_id=last_end):
            self._open.add(self._recount(rec), parse_event(rec.payload))
        self._recent.clear()
        self._recent.extend(self._recount(r) for r in self.store.last_events(self._recent.maxlen or 40))
        self._last_ts = self._recent[-1].timestamp if self._recent else None

    def _recount(self, rec: EventRecord) -> EventRecord:
        # cached counts may come from another token counter
        rec.tokens = self.counter.count(rec.text)
        rec.brief_tokens = self.counter.count(rec.brief)
        return rec

    def _add_summary_item(self, s: SummaryRecord) -> None:
        t = terms(s.text)
        self._index.add(t)
        self._summaries.append(Item(f"summary:{s.id}", s.text, self.counter.count(s.text), t,
                                    len(self._summaries), s.end_ts, kind="summary", end_event=s.end_event))

    def _add_reflection_item(self, r: ReflectionRecord) -> None:
        t = terms(r.content)
        self._index.add(t)
        self._reflection_records[r.id] = r
        self._reflections[r.id] = Item(f"reflection:{r.id}", r.text, self.counter.count(r.text), t, r.id,
                                       r.created_at, kind=r.kind.value, category=r.category)
        self._keys[self._key(r.kind, r.category, r.content)] = r.id

    @staticmethod
    def _key(kind: ReflectionKind, category: Optional[Category], content: str) -> tuple[str, str, str]:
        return (kind.value, category.value if category else "", _norm(content))

    @staticmethod
    def _check_strategy(name: str) -> None:
        if name not in STRATEGIES:
            raise ValueError(f"unknown memory strategy {name!r}; choose one of: {', '.join(STRATEGIES)}")

    # -- recording -------------------------------------------------------------
    def record(self, event: Any) -> int:
        """Append one event (a :mod:`~omniact_sdk.memory.events` model or its
        JSON dict); returns its event id."""
        if isinstance(event, dict):
            event = parse_event(event)
        text = event.render()
        brief = event.brief()
        rec = EventRecord(timestamp=event.timestamp, kind=event.kind, text=text, brief=brief,
                          tokens=self.counter.count(text), brief_tokens=self.counter.count(brief),
                          payload=event.model_dump(mode="json"), topic=event.topic)
        with self._lock:
            trigger = self.boundaries.before(self._open, event, rec)
            if trigger:
                self._close(trigger)
            try:
                with self.store.transaction():
                    rec.id = self.store.add_event(rec)
                    new = self._immediate_reflections(event, rec)
            except BaseException:
                self._load()  # the store rolled back: drop what the caches assumed
                raise
            for r in new:
                self._add_reflection_item(r)
            self._open.add(rec, event)
            self._recent.append(rec)
            if self._all_events is not None:
                self._all_events.append(rec)
            self._last_ts = rec.timestamp
            trigger = self.boundaries.after(self._open, event)
            if trigger:
                self._close(trigger)
            return rec.id

    def _immediate_reflections(self, event: Any, rec: EventRecord) -> list[ReflectionRecord]:
        # Durable facts must not wait for the segment to close.
        if isinstance(event, Preference):
            draft = ReflectionDraft(ReflectionKind.PREFERENCE, event.content, event.category, event.scope,
                                    event.source or "stored")
            r = self._new_reflection(draft, event.timestamp, rec.id, event.expires_at)
        elif isinstance(event, Failure):
            draft = ReflectionDraft(ReflectionKind.FAILURE, event.lesson(), source="engine",
                                    data={"skill": event.skill, "parameters": event.parameters,
                                          "root_cause": event.root_cause,
                                          "corrective_strategy": event.corrective_strategy,
                                          "preempted": event.preempted})
            r = self._new_reflection(draft, event.timestamp, rec.id, None)
        else:
            return []
        return [r] if r is not None else []

    def _new_reflection(self, draft: ReflectionDraft, ts: float, source_event: Optional[int],
                        expires_at: Optional[float], supersedes: Optional[int] = None) -> Optional[ReflectionRecord]:
        """Write a reflection unless an identical active one exists (then refresh it)."""
        key = self._key(draft.kind, draft.category, draft.content)
        existing = self._keys.get(key)
        if existing is not None and existing in self._reflections:
            self.store.update_reflection(existing, last_seen=ts)
            return None
        text = self._reflection_text(draft, ts)
        rec = ReflectionRecord(kind=draft.kind, content=draft.content, text=text, tokens=self.counter.count(text),
                               category=draft.category, scope=draft.scope, source=draft.source,
                               source_event=source_event, data=dict(draft.data), expires_at=expires_at,
                               created_at=ts, supersedes=supersedes)
        if supersedes is not None:
            self.store.update_reflection(supersedes, active=False)
        rec.id = self.store.add_reflection(rec)
        return rec

    @staticmethod
    def _reflection_text(draft: ReflectionDraft, ts: float) -> str:
        date = fmt_time(ts)[:10]
        if draft.kind is ReflectionKind.PRIOR:
            return draft.content
        if draft.kind is ReflectionKind.FAILURE:
            return f"[{date}] {draft.content}"
        label = draft.category.label if draft.category else "note"
        return f"[{date}] {label} ({draft.scope}): {draft.content}"

    def close_segment(self, trigger: str = "manual") -> Optional[int]:
        """Close and compress the open segment now (e.g. at shutdown); its summary id."""
        with self._lock:
            return self._close(trigger)

    def _close(self, trigger: str) -> Optional[int]:
        seg = self._open
        if not seg.records:
            return None
        # Compress outside the store transaction: an LLM compressor may take seconds.
        summary = self.compressor.episodic(seg, trigger)
        drafts = self.compressor.long_term(seg, summary)
        text = summary.render()
        srec = SummaryRecord(start_event=seg.records[0].id, end_event=seg.records[-1].id,
                             start_ts=seg.records[0].timestamp, end_ts=seg.records[-1].timestamp,
                             trigger=trigger, topic=summary.topic, summary=summary.model_dump(), text=text,
                             tokens=self.counter.count(text), created_at=seg.records[-1].timestamp)
        try:
            with self.store.transaction():
                srec.id = self.store.add_summary(srec)
                new = [r for d in drafts
                       if (r := self._new_reflection(d, srec.end_ts, seg.records[-1].id, None)) is not None]
        except BaseException:
            self._load()
            raise
        self._add_summary_item(srec)
        for r in new:
            self._add_reflection_item(r)
        seg.clear()
        return srec.id

    # -- reflective memory -------------------------------------------------
    def add_reflection(
        self,
        content: str,
        *,
        kind: Union[ReflectionKind, str] = ReflectionKind.PREFERENCE,
        category: Union[Category, str, None] = None,
        scope: str = "user",
        source: str = "",
        expires_at: Optional[float] = None,
        supersedes: Optional[int] = None,
        data: Optional[dict[str, Any]] = None,
        timestamp: Optional[float] = None,
    ) -> Optional[int]:
        """Store a reflection directly (a prior, a failure lesson, a preference).

        Conflicting items are all kept; pass ``supersedes=id`` only when the user
        revoked the earlier one. Returns the new id, or the id of the identical
        active item that already existed."""
        kind = ReflectionKind(kind)
        cat = Category.parse(category) if category is not None else (
            Category.SOFT_PREFERENCE if kind is ReflectionKind.PREFERENCE else None)
        if not content.strip():
            raise ValueError("a reflection needs non-empty content")
        ts = timestamp if timestamp is not None else self.now()
        draft = ReflectionDraft(kind, content.strip(), cat, scope, source, dict(data or {}))
        with self._lock:
            if supersedes is not None and supersedes not in self._reflections:
                raise ValueError(f"no active reflection {supersedes} to supersede")
            try:
                with self.store.transaction():
                    rec = self._new_reflection(draft, ts, None, expires_at, supersedes)
            except BaseException:
                self._load()
                raise
            if supersedes is not None:
                self._reflections.pop(supersedes, None)
                self._reflection_records.pop(supersedes, None)
            if rec is None:
                return self._keys.get(self._key(kind, cat, draft.content))
            self._add_reflection_item(rec)
            return rec.id

    def add_skill_priors(self, skills: Iterable["Skill"]) -> int:
        """Static priors: one short note per skill (idempotent). Returns how many are new."""
        added = 0
        for s in skills:
            params = ", ".join(s.parameters_schema().get("properties", {}))
            first = (s.summary().splitlines() or [""])[0]
            before = len(self._reflections)
            self.add_reflection(f"{s.name}({params}): {first}", kind=ReflectionKind.PRIOR, source="skills",
                                scope="agent")
            added += len(self._reflections) > before
        return added

    def reflections(self, kind: Union[ReflectionKind, str, None] = None) -> list[ReflectionRecord]:
        """Active reflections, oldest first."""
        with self._lock:
            out = sorted(self._reflection_records.values(), key=lambda r: r.id)
        if kind is not None:
            out = [r for r in out if r.kind is ReflectionKind(kind)]
        return out

    # -- retrieval -------------------------------------------------------------
    def now(self) -> float:
        """Memory time: the latest event's timestamp (wall clock before any)."""
        return self._last_ts if self._last_ts is not None else self._clock()

    def context(self, request: str, *, strategy: Optional[str] = None,
                budget_tokens: Optional[int] = None) -> MemoryContext:
        """The planner's memory context for ``request``."""
        name = strategy or self.strategy
        self._check_strategy(name)
        budget = budget_tokens or self.budget_tokens
        with self._lock:
            now = self.now()
            view = MemoryView(
                counter=self.counter,
                now=now,
                summaries=list(self._summaries),
                reflections=[it for rid, it in self._reflections.items()
                             if self._reflection_records[rid].live(now)],
                recent=list(self._recent),
                all_events=self._events_all,
                index=self._index,
                window=self.window,
            )
            return STRATEGIES[name](view, request, budget)

    def _events_all(self) -> list[EventRecord]:
        if self._all_events is None:
            self._all_events = [self._recount(r) for r in self.store.events()]
        return list(self._all_events)

    def summaries(self) -> list[SummaryRecord]:
        return self.store.summaries()

    @property
    def open_segment(self) -> OpenSegment:
        return self._open

    def stats(self) -> dict[str, int]:
        counts = self.store.counts()
        counts["open_segment_events"] = len(self._open)
        counts["active_reflections"] = len(self._reflections)
        return counts

    def close(self) -> None:
        self.store.close()

    def __enter__(self) -> "HierarchicalMemory":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_memory(host: "PluginHost", backend: str = "sqlite", *, strategy: str = "full",
                budget_tokens: int = 4000, options: Optional[dict[str, Any]] = None,
                **kwargs: Any) -> HierarchicalMemory:
    """Build the deployment's memory: ``backend`` names a registered memory
    backend (``sqlite``, ``memory`` or a plugin's), ``options`` go to its factory
    (e.g. ``path``); ``kwargs`` go to :class:`HierarchicalMemory`."""
    backends = host.memory_backends()
    if backend not in backends:
        known = ", ".join(sorted(backends)) or "none"
        raise ValueError(f"unknown memory backend {backend!r}; known: {known}")
    store = backends[backend](**(options or {}))
    return HierarchicalMemory(store, strategy=strategy, budget_tokens=budget_tokens, **kwargs)
