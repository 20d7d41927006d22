"""Context strategies, all reading the same store (the paper's ablations).

``raw``            every event verbatim (grows linearly)
``sliding_window`` the last ``window`` events verbatim (default 10)
``turn_summary``   every event compressed on its own, concatenated (grows linearly)
``episodic``       recent events + event-boundary summaries ranked by relevance
                   and recency, under the token budget
``full``           ``episodic`` + reflective memory: active constraints always,
                   relevant failure lessons, preferences and skill notes

Only ``episodic`` and ``full`` honour the budget; the baselines show what
happens without it (``MemoryContext.over_budget``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

from .context import MemoryContext, Section
from .events import fmt_time
from .records import Category, EventRecord, ReflectionKind
from .retrieval import LexicalIndex, terms
from .tokens import TokenCounter

__all__ = ["Item", "MemoryView", "STRATEGIES", "StrategyFn"]


@dataclass
class Item:
    """A retrievable unit with cached tokens and terms."""

    ref: str
    text: str
    tokens: int
    terms: frozenset[str]
    order: int  # chronological position among items of its kind
    timestamp: float
    kind: str = ""
    category: Optional[Category] = None
    end_event: int = 0
    gist: str = ""  # what the item is about, for its embedding
    conflicts: tuple[int, ...] = ()  # ids of rules it contradicts with no clear order


@dataclass
class MemoryView:
    """A read-only snapshot of the memory that strategies render from."""

    counter: TokenCounter
    now: float
    summaries: Sequence[Item]
    reflections: Sequence[Item]
    recent: Sequence[EventRecord]
    all_events: Callable[[], Sequence[EventRecord]]
    index: LexicalIndex
    window: int = 10
    reflective_share: float = 0.45
    recent_share: float = 0.25
    recency_halflife: float = 24.0  # in segments
    episode_fill: float = 0.75  # episodes fill the context up to this share of the budget
    extras: dict = field(default_factory=dict)
    query_vector: Any = None  # the request's embedding, when memory reads by meaning
    vector_of: Callable[[str], Any] = lambda ref: None
    redact: Callable[[str], str] = lambda text: text  # hides revoked rules quoted in old episodes
    related: float = 0.35  # similarity from which an item is about the request


StrategyFn = Callable[[MemoryView, str, int], MemoryContext]


def _lines_context(view: MemoryView, name: str, title: str, records: Sequence[EventRecord], brief: bool,
                   budget: int) -> MemoryContext:
    if not records:
        return MemoryContext(text="", tokens=0, strategy=name, budget_tokens=budget)
    lines = [r.brief if brief else r.text for r in records]
    text = title + "\n" + "\n".join(lines)
    if getattr(view.counter, "additive", False):  # sum the cached per-line counts
        tokens = view.counter.count(title) + sum(r.brief_tokens if brief else r.tokens for r in records)
    else:  # a real tokenizer is asked once
        tokens = view.counter.count(text)
    ids = tuple(f"event:{r.id}" for r in records)
    return MemoryContext(text=text, tokens=tokens, strategy=name, budget_tokens=budget,
                         sections={"history": Section("history", text, tokens, ids)}, included_ids=ids)


def raw(view: MemoryView, request: str, budget: int) -> MemoryContext:
    return _lines_context(view, "raw", "## Interaction history (verbatim)", view.all_events(), False, budget)


def sliding_window(view: MemoryView, request: str, budget: int) -> MemoryContext:
    records = list(view.recent)[-view.window:]
    return _lines_context(view, "sliding_window", f"## Last {view.window} turns", records, False, budget)


def turn_summary(view: MemoryView, request: str, budget: int) -> MemoryContext:
    return _lines_context(view, "turn_summary", "## Interaction history (one line per turn)",
                          view.all_events(), True, budget)


def episodic(view: MemoryView, request: str, budget: int) -> MemoryContext:
    return _ranked(view, request, budget, reflective=False, name="episodic")


def full(view: MemoryView, request: str, budget: int) -> MemoryContext:
    return _ranked(view, request, budget, reflective=True, name="full")


_SECTION_TITLES = {
    "constraints": "### Constraints, preferences and standing instructions in force (a revoked or "
                   "replaced one is not shown)",
    "conflicts": "### Conflicting instructions (ask the user which one holds before acting on either)",
    "lessons": "### Lessons from past failures",
    "skills": "### Skill notes",
    "episodes": "### Earlier episodes",
    "recent": "### Recent turns",
}


def _ranked(view: MemoryView, request: str, budget: int, *, reflective: bool, name: str) -> MemoryContext:
    count = view.counter.count
    query = terms(request)
    header = f"## Memory (as of {fmt_time(view.now)})"
    used = count(header)
    chosen: dict[str, list[Item]] = {k: [] for k in _SECTION_TITLES}
    title_cost = {k: count(t) for k, t in _SECTION_TITLES.items()}
    dropped = 0

    def similarity(item: Item) -> float:
        if view.query_vector is None:
            return 0.0
        vec = view.vector_of(item.ref)
        return float(vec @ view.query_vector) if vec is not None else 0.0

    def cost(section: str, item: Item) -> int:
        # a bullet ("- ") is one token, the section title is paid once
        return item.tokens + 1 + (title_cost[section] if not chosen[section] else 0)

    # 1. Reflective memory: constraints first, then what is relevant.
    if reflective:
        cap = used + int(budget * view.reflective_share)
        ranked = []
        conflicted = {i for it in view.reflections for i in it.conflicts}
        live = {it.order for it in view.reflections}
        for it in view.reflections:
            sim = similarity(it)
            # Words and meaning both count: a lexical hit, or a close enough vector.
            rel = view.index.score(query, it.terms) + (sim if sim >= view.related else 0.0)
            in_conflict = it.order in conflicted or any(c in live for c in it.conflicts)
            if it.kind == ReflectionKind.PREFERENCE.value and in_conflict:
                tier, section = 0, "conflicts"
            elif it.kind == ReflectionKind.PREFERENCE.value and it.category is not None and it.category.is_constraint:
                tier, section = 0, "constraints"
            elif it.kind == ReflectionKind.PRIOR.value:
                if rel <= 0:
                    continue
                tier, section = 2, "skills"
            else:
                section = "lessons" if it.kind == ReflectionKind.FAILURE.value else "constraints"
                tier = 1 if rel > 0 else 3
            ranked.append((tier, -rel, -it.order, section, it))
        ranked.sort(key=lambda r: r[:3])
        for _, _, _, section, it in ranked:
            c = cost(section, it)
            if used + c <= cap:
                chosen[section].append(it)
                used += c
            else:
                dropped += 1

    # 2. Recent turns verbatim, newest first, up to their share.
    cap = used + int(budget * view.recent_share)
    recent_items: list[Item] = []
    for rec in reversed(view.recent):
        shown = view.redact(rec.text)
        it = Item(f"event:{rec.id}", shown, rec.tokens if shown == rec.text else view.counter.count(shown),
                  frozenset(), rec.id, rec.timestamp, end_event=rec.id)
        c = cost("recent", it) if not recent_items else it.tokens + 1
        if used + c > cap:
            break
        recent_items.append(it)
        chosen["recent"].append(it)
        used += c
    first_recent = min((it.end_event for it in recent_items), default=None)

    # 3. Episodic summaries by relevance and recency, filling what is left.
    candidates = [s for s in view.summaries if first_recent is None or s.end_event < first_recent]
    if candidates:
        lexical = [view.index.score(query, s.terms) for s in candidates]
        meaning = _similarities(view, candidates)
        top_l, top_m = (max(lexical) or 1.0), (max(meaning) or 1.0)
        scores = [0.5 * lx / top_l + 0.5 * m / top_m if view.query_vector is not None else lx / top_l
                  for lx, m in zip(lexical, meaning)]
        last = candidates[-1].order
        ranked_s = sorted(
            zip(candidates, scores),
            key=lambda p: -(0.65 * p[1] + 0.35 * math.pow(0.5, (last - p[0].order) / view.recency_halflife)),
        )
        # Episodes fill up to a fixed share of the budget, not to the brim: the
        # context then has the same size whatever the request, early and late,
        # and the headroom is left to constraints and the prompt.
        fill = int(budget * view.episode_fill)
        for it, _ in ranked_s:
            shown = view.redact(it.text)
            if shown != it.text:
                it = Item(it.ref, shown, view.counter.count(shown), it.terms, it.order, it.timestamp, it.kind,
                          it.category, it.end_event, it.gist)
            c = cost("episodes", it)
            if used + c <= fill:
                chosen["episodes"].append(it)
                used += c
            else:
                dropped += 1

    text, sections = _assemble(view, header, chosen)
    tokens = count(text)
    # A tokenizer that is not additive over lines may come out over: trim.
    order = ["episodes", "recent", "skills", "lessons", "constraints", "conflicts"]
    while tokens > budget and any(chosen[k] for k in order):
        for k in order:
            if chosen[k]:
                if k == "episodes":
                    chosen[k].sort(key=lambda it: it.order)
                    chosen[k].pop(0)  # the oldest episode goes first
                else:
                    chosen[k].pop()
                dropped += 1
                break
        text, sections = _assemble(view, header, chosen)
        tokens = count(text)
    ids = tuple(i for s in sections.values() for i in s.ids)
    return MemoryContext(text=text, tokens=tokens, strategy=name, sections=sections, included_ids=ids,
                         budget_tokens=budget, dropped=dropped)


def _similarities(view: MemoryView, items: Sequence[Item]) -> list[float]:
    """Similarity of each item to the request above a floor (0 without vectors), in one product."""
    if view.query_vector is None:
        return [0.0] * len(items)
    import numpy as np

    vecs = [view.vector_of(it.ref) for it in items]
    have = [i for i, v in enumerate(vecs) if v is not None]
    out = [0.0] * len(items)
    if have:
        sims = np.stack([vecs[i] for i in have]) @ view.query_vector
        for i, s in zip(have, sims.tolist()):
            out[i] = max(0.0, s - 0.1)
    return out


def _assemble(view: MemoryView, header: str, chosen: dict[str, list[Item]]) -> tuple[str, dict[str, Section]]:
    count = view.counter.count
    blocks = [header]
    sections: dict[str, Section] = {}
    for key in ("conflicts", "constraints", "lessons", "skills", "episodes", "recent"):
        items = sorted(chosen[key], key=lambda it: (it.timestamp, it.order))
        if not items:
            continue
        body = _SECTION_TITLES[key] + "\n" + "\n".join(f"- {it.text}" for it in items)
        blocks.append(body)
        sections[key] = Section(key, body, count(body), tuple(it.ref for it in items))
    return "\n".join(blocks), sections


STRATEGIES: dict[str, StrategyFn] = {
    "raw": raw,
    "sliding_window": sliding_window,
    "turn_summary": turn_summary,
    "episodic": episodic,
    "full": full,
}
