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
import re
import threading
import time
from collections import deque
from typing import TYPE_CHECKING, Any, Callable, Iterable, Optional, Sequence, Union

from .boundaries import BoundaryDetector, OpenSegment
from .compressor import Compressor, ReflectionDraft, StructuredCompressor
from .context import MemoryContext
from .events import Failure, Preference, UserRequest, fmt_time, parse_event
from .durable import DurableReader, Reading, clauses_of, retracts
from .supersede import SupersedeReader, candidate_rows
from .updates import UPDATE_TOPIC, UpdateReader
from .meaning import CHANGED, REVOKES, REVOKES_UNCUED, SAME, VectorIndex, best_matches, has_change_word, has_replacement, relation, \
    revocation_subject, cosine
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


_NUMBER = re.compile(r"\b\d+(?:[.,]\d+)?\b|\b(?:ten|twenty|thirty|forty|fifty|sixty|seventy|eighty|ninety|hundred|"
                     r"half)\b", re.I)


class HierarchicalMemory:
    """Sensory, episodic and reflective memory over one store.

    :param store: a :class:`~omniact_sdk.memory.store.MemoryStore` (default: in memory)
    :param strategy: default context strategy, one of :data:`STRATEGIES`
    :param budget_tokens: hard budget of ``context()`` for ``episodic`` and ``full``
    :param token_counter: counts planner tokens (default: the estimator)
    :param compressor: closes segments into summaries (default: model-free)
    :param boundaries: event-boundary rules
    :param sensory: the frame FIFO (default: 64 frames per camera)
    :param meaning: read what users say by meaning (the shared sentence-embedding
        model): durable statements without cue words, revocations, retrieval by
        similarity. ``False`` keeps the word-only behaviour; a
        :class:`~omniact_sdk.memory.meaning.DurableReader` brings its own encoder.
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
        meaning: Union[bool, DurableReader] = True,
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
        self._reader: Optional[DurableReader] = meaning if isinstance(meaning, DurableReader) else None
        self._use_meaning = bool(meaning)
        self._updates: Optional[UpdateReader] = None
        self._updates_missing = False  # no usable update weights: change words alone say what is news
        self._judge: Optional[SupersedeReader] = None
        self._judge_missing = False  # no usable supersede weights: similarity thresholds decide
        self._ending: Optional[dict[int, float]] = None
        self._vectors = VectorIndex(None)
        self._load()

    # -- loading -------------------------------------------------------------
    def _load(self) -> None:
        self._index = LexicalIndex()
        self._summaries: list[Item] = []
        self._reflections: dict[int, Item] = {}
        self._reflection_records: dict[int, ReflectionRecord] = {}
        self._keys: dict[tuple[str, str, str], int] = {}
        self._said: list[tuple[str, Any]] = []
        self._last_user_event: Optional[int] = None
        self._all_events: Optional[list[EventRecord]] = None
        last_end = 0
        for s in self.store.summaries():
            self._add_summary_item(s)
            last_end = max(last_end, s.end_event)
        stored = self.store.reflections(active_only=False)
        # Rules replaced by another wording of themselves: nothing to redact.
        self._restated: set[int] = {i for r in stored for i in r.data.get("restates", ())}
        self._retired: list[str] = [r.content for r in stored if not r.active
                                    and r.kind is ReflectionKind.PREFERENCE and r.id not in self._restated]
        for r in stored:
            if r.active:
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

    # -- meaning -------------------------------------------------------------
    @property
    def reader(self) -> Optional[DurableReader]:
        """The durable-statement reader (built on first use: loading the model takes a second)."""
        if self._reader is None and self._use_meaning:
            self._reader = DurableReader()
        if self._reader is not None and self._vectors.encoder is None and self._reader.encoder is not None:
            # First use: index what the store already held (in the background).
            self._vectors.encoder = self._reader.encoder
            self._vectors.enabled = True
            for it in [*self._summaries, *self._reflections.values()]:
                self._vectors.submit(it.ref, self._index_text(it))
        return self._reader

    def embed(self, text: str) -> Any:
        """The embedding memory ranks ``text`` by (None without meaning); cached."""
        if self.reader is None or not self._vectors.enabled:
            return None
        return self._vectors.embed(text)

    def settle(self, timeout: Optional[float] = None) -> None:
        """Wait until every stored item is embedded for retrieval (it happens in the
        background; call this in tests, benchmarks and before a latency-critical read)."""
        self.reader  # noqa: B018 - starts the index on a store loaded from disk
        self._vectors.settle(timeout)

    @staticmethod
    def _index_text(it: Item) -> str:
        # A summary is embedded by its gist (topic, request, evidence); the rest is bookkeeping.
        return it.gist or it.text

    def _vector_now(self, ref: str, text: str) -> Any:
        vec = self._vectors.vector(ref)
        if vec is None and self._vectors.enabled:
            vec = self._vectors.embed(text)
            self._vectors.put(ref, vec)
        return vec

    def _add_summary_item(self, s: SummaryRecord) -> None:
        t = terms(s.text)
        self._index.add(t)
        summary = s.summary or {}
        gist = " ".join(str(x) for x in (summary.get("topic", ""), summary.get("task_request", ""),
                                         *(summary.get("evidence_snippets") or []),
                                         *(summary.get("important_observations") or [])) if x)
        it = Item(f"summary:{s.id}", s.text, self.counter.count(s.text), t, len(self._summaries), s.end_ts,
                  kind="summary", end_event=s.end_event, gist=gist[:240])
        self._summaries.append(it)
        self._vectors.submit(it.ref, self._index_text(it))

    def _add_reflection_item(self, r: ReflectionRecord) -> None:
        t = terms(r.content)
        self._index.add(t)
        self._reflection_records[r.id] = r
        it = Item(f"reflection:{r.id}", r.text, self.counter.count(r.text), t, r.id,
                  r.created_at, kind=r.kind.value, category=r.category, gist=r.content,
                  conflicts=tuple(r.data.get("conflicts_with", ()) or ()))
        self._reflections[r.id] = it
        self._keys[self._key(r.kind, r.category, r.content)] = r.id
        self._vectors.submit(it.ref, r.content)

    def _drop_reflection_item(self, rid: int) -> None:
        self._reflections.pop(rid, None)
        record = self._reflection_records.pop(rid, None)
        if record is not None and record.kind is ReflectionKind.PREFERENCE and rid not in self._restated:
            self._retired.append(record.content)  # old episodes quoting it get redacted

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
            readings = self._read(event)
            try:
                with self.store.transaction():
                    rec.id = self.store.add_event(rec)
                    new, retired = self._immediate_reflections(event, rec, readings)
            except BaseException:
                self._load()  # the store rolled back: drop what the caches assumed
                raise
            for rid in retired:
                self._drop_reflection_item(rid)
            for r in new:
                self._add_reflection_item(r)
            if isinstance(event, UserRequest):
                self._last_user_event = rec.id
            self._open.add(rec, event)
            self._recent.append(rec)
            if self._all_events is not None:
                self._all_events.append(rec)
            self._last_ts = rec.timestamp
            trigger = self.boundaries.after(self._open, event)
            if trigger:
                self._close(trigger)
            return rec.id

    def _read(self, event: Any) -> list[tuple[Reading, bool]]:
        """Durable statements, revocations and news in what a person said, each
        with whether it reports a change (model work happens here, outside the
        store transaction)."""
        self._ending = None
        if not isinstance(event, UserRequest) or self.reader is None:
            return []
        readings = [self._as_change(r) for r in self.reader.read_all(event.text)]
        news = self._news(readings)
        self._ending = self._ends(event.text, readings, event.speaker)
        # What was said but kept as no rule can still be revoked later (it lives on in
        # episode summaries): remember it with its vector.
        self._said.extend((r.text, r.vector) for r, n in zip(readings, news)
                          if not (r.durable or r.revocation or n))
        return [(r, n) for r, n in zip(readings, news) if r.durable or r.revocation or n]

    def _news(self, readings: Sequence[Reading], *, revocations: bool = False, words: bool = True) -> list[bool]:
        """Which sentences report that something changed ("we bought dishwasher-safe
        knives", "Grandma moved into the care home"): the rule they are about may
        no longer hold. None without the model or the shipped update weights."""
        todo = [i for i, r in enumerate(readings) if (revocations or not r.revocation) and r.vector is not None]
        if not todo or not self._vectors.enabled:
            return [False] * len(readings)
        updates = self._update_reader()
        out = [False] * len(readings)
        probs = (updates.probability([readings[i].vector for i in todo], [readings[i].text for i in todo])
                 if updates is not None else [0.0] * len(todo))
        bar = updates.threshold if updates is not None else 1.0
        for i, p in zip(todo, probs):
            out[i] = p >= bar or (words and has_change_word(readings[i].text))
        # The news may sit in one clause ("the model ship has set hard, you can dust around it").
        rest = [(i, c) for i in todo if not out[i] and updates is not None for c in clauses_of(readings[i].text)]
        if rest and updates is not None:
            vecs = self._vectors.encoder.encode([c for _, c in rest])  # type: ignore[union-attr]
            for (i, _), p in zip(rest, updates.probability(vecs, [c for _, c in rest])):
                out[i] = out[i] or p >= bar
        return out

    def pair_rows(self, text: str, readings: Sequence[Reading], speaker: str
                  ) -> tuple[list[int], list[str], list[list[float]]]:
        """The rules in force of ``speaker`` (ids; negative for a sentence said but kept
        as none), their texts, and the :mod:`.supersede` features of ``text`` against
        each: what :meth:`_ends` decides on, and what its reader is trained on."""
        if not self._vectors.enabled or self._vectors.encoder is None:
            return [], [], []
        updates = self._update_reader()
        pieces = [r.text for r in readings if len(readings) > 1]
        pieces += [c for r in readings for c in clauses_of(r.text)]
        whole = self._vectors.embed(text)
        vectors = [whole] + (list(self._vectors.encoder.encode(pieces)) if pieces else [])
        update = max(updates.probability(vectors, [text] + pieces)) if updates is not None else 0.0
        refs: list[int] = []
        cands: list[tuple[str, Any, bool]] = []
        for rid, vec in self._rules():
            r = self._reflection_records[rid]
            if r.scope == speaker:
                refs.append(rid)
                cands.append((r.content, vec, _is_constraint(r.category)))
        # Sentences said but kept as none pile up over months: only the closest few can be meant.
        retired = set(self._retired)
        said = [(i, t, v) for i, (t, v) in enumerate(self._said) if t not in retired]
        if len(said) > _SAID_CANDIDATES and whole is not None:
            said = sorted(said, key=lambda x: -cosine(whole, x[2]))[:_SAID_CANDIDATES]
        for i, text_i, vec in said:
            refs.append(-1 - i)
            cands.append((text_i, vec, False))
        rows = candidate_rows(text, vectors, update=update, new_is_rule=any(r.durable for r in readings),
                              candidates=cands)
        return refs, [c[0] for c in cands], rows

    def _ends(self, text: str, readings: Sequence[Reading], speaker: str) -> Optional[dict[int, float]]:
        """The rules in force that ``text`` ends, with the supersede reader's probability;
        None without that reader (memory then decides by similarity thresholds)."""
        judge = self._supersede_reader()
        if judge is None or not readings:
            return None
        refs, _, rows = self.pair_rows(text, readings, speaker)
        out = {}
        for ref, row in zip(refs, rows):
            p = judge.probability(row)
            if p >= judge.threshold:
                out[ref] = p
        return out

    def _supersede_reader(self) -> Optional[SupersedeReader]:
        if self._judge is None and not self._judge_missing:
            self._judge = self._shipped(SupersedeReader, "supersede reader", "replaced rules are found by similarity")
            self._judge_missing = self._judge is None
        return self._judge

    def _update_reader(self) -> Optional[UpdateReader]:
        if self._updates is None and not self._updates_missing:
            self._updates = self._shipped(UpdateReader, "update reader", "changes are found by change words")
            self._updates_missing = self._updates is None
        return self._updates

    def _shipped(self, make: Callable[[], Any], what: str, instead: str) -> Any:
        """A reader on its shipped weights, or None (with one warning) when they are
        missing or were trained on another encoder's embeddings."""
        try:
            reader = make()
            encoder = getattr(self._vectors.encoder, "name", None)
            if reader.encoder_name != encoder:
                raise ValueError(f"its weights are for {reader.encoder_name!r}, not {encoder!r}")
            return reader
        except (OSError, ValueError) as exc:
            log.warning("memory: no %s (%s); %s", what, exc, instead)
            return None

    def _as_change(self, reading: Reading) -> Reading:
        """A sentence read as no rule that changes a rule in force to a new value
        ("volume 25 is too quiet now, I prefer 40") is a rule: it replaces that one."""
        if reading.durable or reading.revocation or reading.vector is None or not self._vectors.enabled:
            return reading
        if not has_change_word(reading.text) or not _NUMBER.search(reading.text):
            return reading
        with self._lock:
            rules = self._rules()
        best = best_matches(reading.vector, rules)
        if not best or best[0][0] < CHANGED:
            return reading
        old = self._reflection_records[best[0][1]]
        label = str(old.data.get("label") or "preference")
        if label not in ("constraint", "preference", "instruction", "fact"):
            label = "preference"
        return Reading(reading.text, label, reading.score, reading.vector)

    def _immediate_reflections(self, event: Any, rec: EventRecord,
                               readings: list[Reading]) -> tuple[list[ReflectionRecord], list[int]]:
        # Durable facts, revocations and lessons must not wait for the segment to close.
        new: list[ReflectionRecord] = []
        retired: list[int] = []
        if isinstance(event, Preference):
            draft = ReflectionDraft(ReflectionKind.PREFERENCE, event.content, event.category, event.scope,
                                    event.source or "stored")
            self._upsert(draft, event.timestamp, rec.id, event.expires_at, None, new, retired)
        elif isinstance(event, Failure):
            draft = ReflectionDraft(ReflectionKind.FAILURE, event.lesson(), source="engine",
                                    data={"skill": event.skill, "parameters": event.parameters,
                                          "root_cause": event.root_cause,
                                          "corrective_strategy": event.corrective_strategy,
                                          "preempted": event.preempted})
            # One lesson per failure: the engine's reflection replaces the bare
            # lesson a segment made from the same failed call's result code.
            bare = next((rid for rid, r in sorted(self._reflection_records.items(), reverse=True)
                         if r.kind is ReflectionKind.FAILURE and r.source == "result"
                         and r.data.get("skill") == event.skill
                         and (r.data.get("parameters") or {}) == dict(event.parameters)), None)
            r = self._new_reflection(draft, event.timestamp, rec.id, None, bare)
            if r is not None:
                new.append(r)
                if bare is not None:
                    retired.append(bare)
        elif isinstance(event, UserRequest):
            for reading, news in readings:
                if reading.revocation:
                    self._revoke(reading, event, rec.id, new, retired)
                    continue
                changed = (self._supersede_by_news(reading, event.speaker, event.timestamp, rec.id, retired)
                           if news else None)
                if reading.durable:
                    draft = ReflectionDraft(ReflectionKind.PREFERENCE, reading.text, reading.category,
                                            event.speaker, "said", {"label": reading.label})
                    if changed is not None:
                        draft.data["replaces"] = [changed]
                    self._upsert(draft, event.timestamp, rec.id, None, reading.vector, new, retired)
                elif changed is not None:
                    # News that is no rule itself but changes one ("the bank cancelled that Visa"):
                    # it stands where the rule stood, so the planner knows why.
                    draft = ReflectionDraft(ReflectionKind.PREFERENCE, reading.text, Category.DECISION_RULE,
                                            event.speaker, "said", {"label": "update", "replaces": [changed]})
                    r = self._new_reflection(draft, event.timestamp, rec.id, None, changed if changed > 0 else None)
                    if r is not None:
                        new.append(r)
                else:
                    self._said.append((reading.text, reading.vector))
            if self._ending:
                self._retire_ended(event, readings, rec.id, retired)
        return new, retired

    def _retire_ended(self, event: UserRequest, readings: list[tuple[Reading, bool]], source_event: int,
                      retired: list[int]) -> None:
        """Retire what the supersede reader says this utterance ends and nothing above
        retired yet. A health or safety rule goes only for news or a word that
        retracts, never for a wish."""
        news = any(n for _, n in readings) or retracts(event.text)
        for ref in sorted(self._ending or {}, key=lambda k: -(self._ending or {})[k]):
            if ref < 0:
                if -1 - ref < len(self._said):
                    self._retire_said(self._said[-1 - ref][0], event.timestamp, source_event)
                continue
            old = self._reflection_records.get(ref)
            if old is None or ref in retired or not old.active:
                continue
            if _is_constraint(old.category) and not news:
                continue
            self.store.update_reflection(ref, active=False)
            retired.append(ref)

    def _supersede_by_news(self, reading: Reading, speaker: str, ts: float, source_event: int,
                           retired: list[int]) -> Optional[int]:
        """Retire the rule in force (or the sentence said but kept as none) that a news
        sentence is most about, by its whole or one of its clauses; returns its id
        (negative for a said sentence), or None when nothing is close enough. Only the
        speaker's own rules: set against another person's, it is a conflict to ask about."""
        if self._ending is not None:
            return self._best_ended(reading, ts, source_event, retired)
        vectors = [reading.vector]
        clauses = clauses_of(reading.text)
        if clauses:
            vectors.extend(self._vectors.encoder.encode(clauses))  # type: ignore[union-attr]
        rules = [(rid, v) for rid, v in self._rules(retired) if self._reflection_records[rid].scope == speaker]
        rules += [(-1 - i, v) for i, (_, v) in enumerate(self._said)]
        best: dict[int, float] = {}
        for vec in vectors:
            for sim, rid in best_matches(vec, rules):
                best[rid] = max(best.get(rid, -1.0), sim)
        if not best:
            return None
        rid, sim = max(best.items(), key=lambda kv: kv[1])
        if sim < UPDATE_TOPIC:
            return None
        if rid < 0:
            self._retire_said(self._said[-1 - rid][0], ts, source_event)
            return rid
        old = self._reflection_records[rid]
        if _is_constraint(old.category) and reading.label == "preference":
            return None  # a craving ("I'd love something sweet now") lifts no health or safety rule
        self.store.update_reflection(rid, active=False)
        retired.append(rid)
        return rid

    def _best_ended(self, reading: Reading, ts: float, source_event: int, retired: list[int]) -> Optional[int]:
        """The supersede reader's most likely rule ended by this news, retired; None if none."""
        for ref in sorted(self._ending or {}, key=lambda k: -(self._ending or {})[k]):
            if ref < 0:
                if -1 - ref < len(self._said):
                    self._retire_said(self._said[-1 - ref][0], ts, source_event)
                    return ref
                continue
            old = self._reflection_records.get(ref)
            if old is None or ref in retired:
                continue
            if _is_constraint(old.category) and reading.label == "preference":
                continue
            self.store.update_reflection(ref, active=False)
            retired.append(ref)
            return ref
        return None

    def _rules(self, exclude: Iterable[int] = ()) -> list[tuple[int, Any]]:
        """Active user rules (preference-kind reflections) with their vectors."""
        skip = set(exclude)
        return [(rid, self._vector_now(f"reflection:{rid}", r.content))
                for rid, r in self._reflection_records.items()
                if r.kind is ReflectionKind.PREFERENCE and rid not in skip]

    def _upsert(self, draft: ReflectionDraft, ts: float, source_event: Optional[int], expires_at: Optional[float],
                vector: Any, new: list[ReflectionRecord], retired: list[int]) -> None:
        """Store a durable rule; it replaces the older rules it restates or changes,
        and is marked as conflicting with an opposed rule of another speaker."""
        replaced: list[int] = []
        restated: list[int] = []
        conflicts: list[int] = []
        if self._vectors.enabled and draft.kind is ReflectionKind.PREFERENCE:
            vec = vector if vector is not None else self._vectors.embed(draft.content)
            for sim, rid in best_matches(vec, self._rules(retired)):
                old = self._reflection_records[rid]
                if self._key(old.kind, old.category, old.content) == self._key(draft.kind, draft.category,
                                                                                 draft.content):
                    continue  # identical: refreshed below
                family = _is_constraint(old.category) == _is_constraint(draft.category)
                how = relation(draft.content, old.content, sim, same_speaker=old.scope == draft.scope,
                               same_family=family)
                if (how == "adds" and draft.source != "said" and old.source == "said" and sim >= CHANGED
                        and old.source_event is not None and old.source_event == self._last_user_event):
                    how = "replaces"  # a curated wording (store_memory, an LLM) of what was just said
                    restated.append(rid)
                elif how == "replaces" and sim >= SAME:
                    restated.append(rid)
                if how == "replaces":
                    replaced.append(rid)
                elif how == "conflicts":
                    conflicts.append(rid)
            if has_change_word(draft.content):  # "we switched to ...": an unread older sentence is replaced
                for sim, i in best_matches(vec, [(i, v) for i, (_, v) in enumerate(self._said)]):
                    if sim < CHANGED + 0.05:
                        break
                    self._retire_said(self._said[i][0], ts, source_event or 0)
            vector = vec
        if conflicts:
            draft.data["conflicts_with"] = conflicts
        if restated:
            draft.data["restates"] = restated
            self._restated.update(restated)
        r = self._new_reflection(draft, ts, source_event, expires_at, replaced[0] if replaced else None)
        if r is None:
            return
        for rid in replaced[1:]:
            self.store.update_reflection(rid, active=False)
        retired.extend(replaced)
        if vector is not None:
            self._vectors.put(f"reflection:{r.id}", vector)
        new.append(r)

    def _revoke(self, reading: Reading, event: UserRequest, source_event: int, new: list[ReflectionRecord],
                retired: list[int]) -> None:
        """Retire the rule a revocation is about; keep what it says holds now."""
        if not self._vectors.enabled:
            return
        subject = self._vectors.embed(revocation_subject(reading.text))
        # Candidates: the rules in force, and (negative ids) sentences said but kept as none.
        # Without a word that retracts anything, a health or safety rule is lifted only by
        # news ("the allergist retested Maya, berries are fine"), never by a wish ("Dad
        # would love some chocolate now" leaves "Dad is diabetic" in force).
        cued = retracts(reading.text)
        lifts = cued or self._news([reading], revocations=True, words=False)[0]
        rules = [(rid, v) for rid, v in self._rules(retired)
                 if lifts or not _is_constraint(self._reflection_records[rid].category)]
        rules += [(-1 - i, v) for i, (_, v) in enumerate(self._said)]
        whole = dict((rid, s) for s, rid in best_matches(reading.vector, rules))
        scored = sorted(((max(s, whole.get(rid, 0.0)), rid) for s, rid in best_matches(subject, rules)),
                        reverse=True)
        # Without a word that retracts anything the reading is less sure: the rule
        # it would retire must be closer ("reorder the usual biscuits" retires nothing).
        bar = REVOKES if cued else REVOKES_UNCUED
        if not scored or scored[0][0] < bar:
            log.info("memory: %r revokes nothing stored", reading.text)
            # Nothing to revoke: the sentence may state a rule of its own ("for deliveries,
            # I prefer contactless drop-off"); keep it as one, and a later change may replace it.
            self._said.append((reading.text, reading.vector))
            draft = ReflectionDraft(ReflectionKind.PREFERENCE, reading.text, Category.DECISION_RULE,
                                    event.speaker, "said", {"label": "revocation"})
            self._upsert(draft, event.timestamp, source_event, None, reading.vector, new, retired)
            return
        top = scored[0][0]
        chosen = [rid for s, rid in scored if s >= max(bar, top - 0.05)]
        targets = [rid for rid in chosen if rid > 0]
        for rid in chosen:
            if rid < 0:  # a sentence that was never a rule: keep it retired, for old episodes
                self._retire_said(self._said[-1 - rid][0], event.timestamp, source_event)
        for rid in targets[1:]:
            self.store.update_reflection(rid, active=False)
        if has_replacement(reading.text):
            draft = ReflectionDraft(ReflectionKind.PREFERENCE, reading.text, Category.DECISION_RULE,
                                    event.speaker, "said", {"label": "revocation", "revokes": targets})
            r = self._new_reflection(draft, event.timestamp, source_event, None, targets[0] if targets else None)
            if r is not None:
                new.append(r)
        elif targets:
            self.store.update_reflection(targets[0], active=False)
        retired.extend(targets)

    def _retire_said(self, sentence: str, ts: float, source_event: int) -> None:
        """Record a revoked sentence that was never a rule (inactive), so old episodes
        quoting it are redacted, also after a restart."""
        if sentence in self._retired:
            return
        rec = ReflectionRecord(kind=ReflectionKind.PREFERENCE, content=sentence, text=sentence,
                               tokens=self.counter.count(sentence), category=Category.FACT, source="said",
                               source_event=source_event, data={"retired": "revoked before it was read as a rule"},
                               active=False, created_at=ts)
        self.store.add_reflection(rec)
        self._retired.append(sentence)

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
        if self.reader is not None and self.reader.uses_model:
            drafts = [d for d in drafts if d.source != "said"]  # read by meaning when recorded
        try:
            with self.store.transaction():
                srec.id = self.store.add_summary(srec)
                new: list[ReflectionRecord] = []
                retired: list[int] = []
                for d in drafts:
                    if d.kind is ReflectionKind.PREFERENCE:
                        self._upsert(d, srec.end_ts, seg.records[-1].id, None, None, new, retired)
                    elif (r := self._new_reflection(d, srec.end_ts, seg.records[-1].id, None)) is not None:
                        new.append(r)
        except BaseException:
            self._load()
            raise
        self._add_summary_item(srec)
        for rid in retired:
            self._drop_reflection_item(rid)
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
                self._drop_reflection_item(supersedes)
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

    def forget_reflection(self, reflection_id: int) -> bool:
        """Deactivate one active reflection (an administrator's delete: ``omniact
        serve``'s ``DELETE /v1/memory/reflections/ID``); False if none is active
        under that id. The row stays in the store, inactive, as a revoked rule does."""
        with self._lock:
            if reflection_id not in self._reflection_records:
                return False
            with self.store.transaction():
                self.store.update_reflection(reflection_id, active=False)
            self._drop_reflection_item(reflection_id)
            return True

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
        query_vector = None
        if self.reader is not None and self._vectors.enabled and request.strip():
            query_vector = self._vectors.embed(request)  # cached: the planner embeds it too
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
                query_vector=query_vector,
                vector_of=self._vectors.vector,
                redact=self._redact,
            )
            return STRATEGIES[name](view, request, budget)

    def _redact(self, text: str) -> str:
        """An old episode that quotes a since revoked or replaced rule shows that
        it was revoked, not the rule: the planner must not act on it."""
        if not self._retired:
            return text
        return redact_retired(text, self._retired)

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


def _is_constraint(category: Optional[Category]) -> bool:
    return category is not None and category.is_constraint


_PIECE = re.compile(r"( — |; | / | \| |\"|: )")
_WORDS = re.compile(r"[a-z0-9']+")
_SAID_CANDIDATES = 16
_REVOKED = "(a rule since revoked or replaced)"


def _grams(words: list[str], n: int) -> set[tuple[str, ...]]:
    return {tuple(words[i:i + n]) for i in range(len(words) - n + 1)}


def redact_retired(text: str, retired: Sequence[str], n: int = 5) -> str:
    """Replace each piece of ``text`` that quotes a retired sentence (shares a run
    of ``n`` words with it, or all of it when shorter) with a marker."""
    grams: set[tuple[str, ...]] = set()
    shorts: list[list[str]] = []
    for sentence in retired:
        words = _WORDS.findall(sentence.lower())
        if len(words) >= n:
            grams |= _grams(words, n)
        elif words:
            shorts.append(words)
    parts = _PIECE.split(text)
    changed = False
    for i in range(0, len(parts), 2):
        words = _WORDS.findall(parts[i].lower())
        hit = bool(grams & _grams(words, n)) or any(
            _grams(words, len(w)) & {tuple(w)} for w in shorts)
        if hit:
            parts[i] = _REVOKED
            changed = True
    return "".join(parts) if changed else text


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
