"""Compressors turn a closed episodic segment into the paper's episodic
summary and extract durable reflections from it.

:class:`StructuredCompressor` (the default) needs no model: the agent's own
events are structured, so the summary is assembled from them, keeping the
user's words verbatim as evidence. The LLM compressor
(:mod:`omniact_sdk.memory.llm_compressor`) is optional.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Optional, Protocol, Union, runtime_checkable

from pydantic import BaseModel, ConfigDict, Field, field_validator

from .boundaries import OpenSegment
from .events import (PREFERENCE_CUE, Failure, Note, Observation, PlannerStepEvent, Preference,
                     SkillResultEvent, UserRequest, _clip, fmt_time)
from .records import Category, ReflectionKind

__all__ = ["Compressor", "EpisodicSummary", "ReflectionDraft", "StructuredCompressor", "EPISODIC_KEYS"]

EPISODIC_KEYS = ("topic", "timestamp", "source_turn_range", "task_request", "interaction_summary",
                 "actions_or_skills", "outcome", "important_observations", "open_questions",
                 "evidence_snippets")
_SENTENCE = re.compile(r"(?<=[.!?])\s+")


def _as_list(value: object) -> list[str]:
    if value is None or value == "":
        return []
    if isinstance(value, (list, tuple)):
        return [str(v) for v in value if str(v).strip()]
    return [str(value)]


class EpisodicSummary(BaseModel):
    """One keyframe summary with the paper's episodic keys."""

    model_config = ConfigDict(extra="ignore")

    topic: str = ""
    timestamp: str = ""
    source_turn_range: str = ""
    task_request: str = ""
    interaction_summary: str = ""
    actions_or_skills: list[str] = Field(default_factory=list)
    outcome: str = ""
    important_observations: list[str] = Field(default_factory=list)
    open_questions: list[str] = Field(default_factory=list)
    evidence_snippets: list[str] = Field(default_factory=list)

    @field_validator("actions_or_skills", "important_observations", "open_questions", "evidence_snippets",
                     mode="before")
    @classmethod
    def _lists(cls, v: object) -> list[str]:
        return _as_list(v)

    @field_validator("topic", "timestamp", "source_turn_range", "task_request", "interaction_summary",
                     "outcome", mode="before")
    @classmethod
    def _strings(cls, v: object) -> str:
        if isinstance(v, (list, tuple)):
            return "; ".join(str(x) for x in v)
        return "" if v is None else str(v)

    def render(self) -> str:
        """Compact text for the planner context; empty keys are left out."""
        parts = [f"[{self.timestamp}] {self.topic or 'episode'}"]
        if self.task_request:
            parts.append(f"request: {self.task_request}")
        if self.interaction_summary:
            parts.append(f"summary: {self.interaction_summary}")
        if self.actions_or_skills:
            parts.append("actions: " + "; ".join(self.actions_or_skills))
        if self.outcome:
            parts.append(f"outcome: {self.outcome}")
        if self.important_observations:
            parts.append("observed: " + "; ".join(self.important_observations))
        if self.open_questions:
            parts.append("open: " + "; ".join(self.open_questions))
        if self.evidence_snippets:
            parts.append("evidence: " + " | ".join(f'"{s}"' for s in self.evidence_snippets))
        return " — ".join(parts)


@dataclass
class ReflectionDraft:
    """A reflective item a compressor proposes; the memory dedupes and stores it."""

    kind: ReflectionKind
    content: str
    category: Optional[Category] = None
    scope: str = "user"
    source: str = ""
    data: dict = field(default_factory=dict)


@runtime_checkable
class Compressor(Protocol):
    def episodic(self, segment: OpenSegment, trigger: str) -> EpisodicSummary: ...

    def long_term(self, segment: OpenSegment, summary: EpisodicSummary) -> list[ReflectionDraft]: ...


def segment_range(segment: OpenSegment) -> str:
    return f"events {segment.records[0].id}-{segment.records[-1].id}"


def segment_time(segment: OpenSegment) -> str:
    start, end = segment.records[0].timestamp, segment.records[-1].timestamp
    a, b = fmt_time(start), fmt_time(end)
    return a if a == b else f"{a} to {b[11:] if a[:10] == b[:10] else b}"


# Which reflective category a user's sentence most likely states.
_HARD = re.compile(r"\b(allerg\w*|never|must(?:n't| not)?|can't|cannot|can not|do not|don't|avoid|no more|"
                   r"wheelchair|diabet\w*|vegan|vegetarian|gluten|lactose)\b", re.I)
_TIME = re.compile(r"\b(before|after|until|by)\s+\d|\b\d{1,2}(:\d\d)?\s*(am|pm)\b|\bo'clock\b", re.I)
_NOW = re.compile(r"\b(today|tonight|right now|this (morning|afternoon|evening|week)|lately|currently)\b", re.I)


def classify_statement(sentence: str) -> Category:
    if _TIME.search(sentence) and re.search(r"\b(always|every|never|only)\b", sentence, re.I):
        return Category.TIME_CONSTRAINT
    if _HARD.search(sentence):
        return Category.HARD_PREFERENCE
    if _NOW.search(sentence):
        return Category.CURRENT_NEED
    return Category.SOFT_PREFERENCE


def preference_sentences(text: str) -> list[str]:
    """Sentences of a user utterance that state a durable preference or constraint."""
    out = []
    for sentence in _SENTENCE.split(" ".join(text.split())):
        if sentence and PREFERENCE_CUE.search(sentence) and not sentence.rstrip().endswith("?"):
            out.append(_clip(sentence, 300))
    return out


class StructuredCompressor:
    """Model-free compression from the structured events of a segment."""

    def __init__(self, *, max_items: int = 4, max_chars: int = 140) -> None:
        self.max_items = max_items
        self.max_chars = max_chars

    def episodic(self, segment: OpenSegment, trigger: str) -> EpisodicSummary:
        n, clip = self.max_items, self.max_chars
        requests = [e for e in segment.events if isinstance(e, UserRequest)]
        steps = [e for e in segment.events if isinstance(e, PlannerStepEvent)]
        results = [e for e in segment.events if isinstance(e, SkillResultEvent)]
        failures = [e for e in segment.events if isinstance(e, Failure)]
        notes = [e for e in segment.events if isinstance(e, (Note, Observation))]
        prefs = [e for e in segment.events if isinstance(e, Preference)]

        actions: list[str] = []
        for r in results:
            label = f"{r.skill} {r.code}"
            if label not in actions:
                actions.append(label)
        if not results:
            for s in steps:
                for a in s.actions:
                    if a not in actions:
                        actions.append(_clip(a, 80))
        outcome = ""
        if failures:
            outcome = _clip(failures[-1].body(), clip * 2)
        elif results:
            last = results[-1]
            outcome = f"{last.skill} {last.code}" + (f": {_clip(last.message, clip)}" if last.message else "")
        elif any(s.final for s in steps):
            outcome = "task complete"
        observations = [_clip(f"{e.source + ': ' if e.source else ''}{_first_sentence(e.text)}", clip)
                        for e in notes][:n]
        observations += [_clip(f.lesson(), clip * 2) for f in failures][: max(0, n - len(observations))]
        questions = [s.question for s in steps if s.question]
        if questions and isinstance(segment.events[-1], PlannerStepEvent) and segment.events[-1].question:
            open_questions = [_clip(questions[-1], clip)]
        else:
            open_questions = []
        evidence = [p.content for p in prefs]
        for r in requests:
            evidence += [s for s in preference_sentences(r.text) if s not in evidence]
        counts = []
        for label, items in (("user turn", requests), ("planner step", steps), ("skill call", results),
                             ("note", notes), ("failure", failures)):
            if items:
                counts.append(f"{len(items)} {label}{'s' if len(items) > 1 else ''}")
        return EpisodicSummary(
            topic=segment.topic or _topic_from(requests, notes, results),
            timestamp=segment_time(segment),
            source_turn_range=segment_range(segment),
            task_request=" / ".join(_clip(r.text, clip) for r in requests[:2]),
            interaction_summary=", ".join(counts) + f"; closed by {trigger.replace('_', ' ')}",
            actions_or_skills=actions[: n + 2],
            outcome=outcome,
            important_observations=observations,
            open_questions=open_questions,
            evidence_snippets=evidence[:n],
        )

    def long_term(self, segment: OpenSegment, summary: EpisodicSummary) -> list[ReflectionDraft]:
        """Durable items the user stated in words (explicit ``Preference`` and
        ``Failure`` events are stored when they are recorded)."""
        drafts: list[ReflectionDraft] = []
        stored = any(isinstance(e, Preference) for e in segment.events)
        if stored:  # the planner already chose what to remember from this segment
            return drafts
        for event in segment.events:
            if isinstance(event, UserRequest):
                for sentence in preference_sentences(event.text):
                    drafts.append(ReflectionDraft(kind=ReflectionKind.PREFERENCE, content=sentence,
                                                  category=classify_statement(sentence),
                                                  scope=event.speaker, source="said"))
        failed = [e for e in segment.events if isinstance(e, SkillResultEvent) and not e.ok]
        if failed and not any(isinstance(e, Failure) for e in segment.events):
            last = failed[-1]
            drafts.append(ReflectionDraft(
                kind=ReflectionKind.FAILURE, source="result",
                content=f"{last.skill} returned {last.code}" + (f": {last.message}" if last.message else ""),
                data={"skill": last.skill, "parameters": last.parameters}))
        return drafts


def _first_sentence(text: str) -> str:
    return (_SENTENCE.split(" ".join(text.split()), maxsplit=1) or [""])[0]


def _topic_from(requests: list[UserRequest], notes: list[Union[Note, Observation]],
                results: list[SkillResultEvent]) -> str:
    if requests:
        return _clip(requests[0].text, 60)
    if notes:
        return _clip(_first_sentence(notes[0].text), 60)
    if results:
        return results[0].skill
    return "episode"
