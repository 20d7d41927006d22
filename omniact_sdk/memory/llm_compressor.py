"""Optional LLM compressor over an OpenAI-compatible ``/chat/completions``
endpoint (vLLM, llama.cpp server, Ollama, hosted APIs), stdlib HTTP only.

Prompts follow the paper's appendix "Memory Compression Prompts": an
episodic interaction-log writer and a long-term compaction assistant, both
answering strict JSON. Any transport or format error falls back to the
model-free compressor for that segment, so memory keeps working offline.
"""

from __future__ import annotations

import json
import logging
import re
from typing import Any, Optional

from .boundaries import OpenSegment
from .compressor import (EPISODIC_KEYS, EpisodicSummary, ReflectionDraft, StructuredCompressor, segment_range,
                         segment_time)
from .events import UserRequest, fmt_time
from .records import Category, ReflectionKind

__all__ = ["CompressorError", "EPISODIC_SYSTEM", "LONG_TERM_SYSTEM", "OpenAICompatibleCompressor"]

log = logging.getLogger("omniact.memory.llm")

EPISODIC_SYSTEM = (
    "You are an episodic interaction log writer for an embodied planner. Summarize what happened in this "
    "interaction segment as an operational log, not as long-term memory. Preserve chronology, task context, "
    "concrete observations, tools, skills, actions, useful parameters, outcomes, errors, and unresolved "
    "questions. Do not infer durable user preferences unless the user explicitly stated one; if present, keep "
    "it as evidence rather than as the main focus. Return strict JSON with keys: " + ", ".join(EPISODIC_KEYS) + "."
)

EPISODIC_USER = """Level: Episodic
Device: {profile_name}
Trigger: {trigger_reason}
Suggested topic: {topic}
Summary timestamp: {created_at}
Source turn range: {source_turn_range}

Write this as an episodic interaction log. Prioritize timestamped task flow, user request, planner actions or \
skills, execution result, and concrete feedback. Do not compress it into stable preference rules; long-term \
summaries will handle cross-session preference and experience extraction.

Source text:
{source_text}"""

LONG_TERM_KEYS = ("topic", "hard_preferences", "soft_preferences", "current_needs", "time_constraints",
                  "forbidden_items", "decision_rules", "stable_user_preferences", "priority_order",
                  "evidence_snippets")

LONG_TERM_SYSTEM = (
    "You are a memory compaction assistant for an embodied planner. Do not summarize chronology. Extract the "
    "durable decision rules future planning must obey. Return strict JSON with keys: "
    + ", ".join(LONG_TERM_KEYS) + ".\n\nGuidance:\nExtract only the information that should affect future "
    "decisions. Prefer durable user preferences and hard constraints over one-off event narration. If a current "
    "temporary need exists, keep it in current_needs instead of stable_user_preferences. For long-term "
    "summaries, read episodic interaction logs as evidence and extract stable user preferences, recurring "
    "constraints, and reusable task execution experience. Use decision_rules for reusable planning or "
    "skill-selection lessons learned from repeated interactions."
)

LONG_TERM_USER = """Level: long_term
Device: {profile_name}
Trigger: {trigger_reason}
Suggested topic: {topic}

{level_specific_guidance}

Source text:
{source_text}"""

_LONG_TERM_GUIDANCE = ("Read the episodic log and the user's own words below. Return empty lists for keys "
                       "with nothing durable; never invent preferences the user did not state.")

_KEY_CATEGORY = {
    "hard_preferences": Category.HARD_PREFERENCE,
    "soft_preferences": Category.SOFT_PREFERENCE,
    "current_needs": Category.CURRENT_NEED,
    "time_constraints": Category.TIME_CONSTRAINT,
    "forbidden_items": Category.FORBIDDEN_ITEM,
    "decision_rules": Category.DECISION_RULE,
    "stable_user_preferences": Category.STABLE_PREFERENCE,
    "priority_order": Category.PRIORITY,
}


class CompressorError(RuntimeError):
    """The endpoint failed or answered something that is not the asked-for JSON."""


def _json_object(content: str) -> dict[str, Any]:
    text = content.strip()
    fence = re.match(r"^```(?:json)?\s*(.*?)\s*```$", text, re.S)
    if fence:
        text = fence.group(1)
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        start, end = text.find("{"), text.rfind("}")
        if start < 0 or end <= start:
            raise CompressorError(f"the model did not answer JSON: {content[:120]!r}") from None
        try:
            data = json.loads(text[start:end + 1])
        except json.JSONDecodeError as exc:
            raise CompressorError(f"the model answered malformed JSON: {exc}") from None
    if not isinstance(data, dict):
        raise CompressorError("the model answered JSON that is not an object")
    return data


class OpenAICompatibleCompressor:
    """Summaries written by a chat model; falls back to the model-free
    compressor when the endpoint fails. ``base_url`` is the API root
    (``http://127.0.0.1:8080/v1``); ``/chat/completions`` is appended."""

    def __init__(self, base_url: str, model: str, *, api_key: Optional[str] = None, timeout_s: float = 30.0,
                 profile_name: str = "omniact", max_source_chars: int = 12000, temperature: float = 0.0,
                 long_term: bool = True, fallback: Optional[StructuredCompressor] = None) -> None:
        from ..models.openai_chat import OpenAIChatClient

        if not base_url.startswith(("http://", "https://")):
            raise ValueError(f"base_url must be an http(s) URL, got {base_url!r}")
        # One HTTP client for every model call in the SDK; the fallback compressor
        # stands in for retries, so a failing endpoint costs one attempt.
        self.client = OpenAIChatClient(base_url, model, api_key=api_key, api_key_env="", timeout=timeout_s,
                                       max_retries=0, temperature=temperature, max_tokens=None,
                                       extra_body={"response_format": {"type": "json_object"}})
        self.url = self.client.url
        self.model = model
        self.profile_name = profile_name
        self.max_source_chars = max_source_chars
        self.use_long_term = long_term
        self.fallback = fallback or StructuredCompressor()
        self.failures = 0  # calls that fell back

    # -- transport ---------------------------------------------------------
    def chat(self, system: str, user: str) -> dict[str, Any]:
        from ..models.errors import ModelError
        from ..models.openai_chat import system_message, user_message

        try:
            completion = self.client.chat([system_message(system), user_message(user)])
        except ModelError as exc:
            raise CompressorError(f"{self.url}: {exc}") from None
        return _json_object(completion.text)

    # -- compression ---------------------------------------------------------
    def _source(self, segment: OpenSegment) -> str:
        text = "\n".join(r.text for r in segment.records)
        if len(text) > self.max_source_chars:  # keep the beginning and the end of long segments
            half = self.max_source_chars // 2
            text = text[:half] + "\n[...]\n" + text[-half:]
        return text

    def episodic_prompt(self, segment: OpenSegment, trigger: str) -> str:
        return EPISODIC_USER.format(
            profile_name=self.profile_name, trigger_reason=trigger, topic=segment.topic or "none",
            created_at=fmt_time(segment.records[-1].timestamp), source_turn_range=segment_range(segment),
            source_text=self._source(segment))

    def episodic(self, segment: OpenSegment, trigger: str) -> EpisodicSummary:
        try:
            data = self.chat(EPISODIC_SYSTEM, self.episodic_prompt(segment, trigger))
            summary = EpisodicSummary.model_validate(data)
        except (CompressorError, ValueError) as exc:
            self.failures += 1
            log.warning("episodic compression fell back to the model-free compressor: %s", exc)
            return self.fallback.episodic(segment, trigger)
        # The store's own bookkeeping wins over what the model copied.
        return summary.model_copy(update={"timestamp": segment_time(segment),
                                          "source_turn_range": segment_range(segment)})

    def long_term(self, segment: OpenSegment, summary: EpisodicSummary) -> list[ReflectionDraft]:
        # Failure lessons come from the engine's structured events, not the model.
        drafts = [d for d in self.fallback.long_term(segment, summary) if d.kind is ReflectionKind.FAILURE]
        said = [e for e in segment.events if isinstance(e, UserRequest)]
        if not self.use_long_term or not said:
            return drafts
        source = summary.render() + "\n\nUser's words:\n" + "\n".join(f"{e.speaker}: {e.text}" for e in said)
        prompt = LONG_TERM_USER.format(profile_name=self.profile_name, trigger_reason="segment closed",
                                       topic=summary.topic or "none",
                                       level_specific_guidance=_LONG_TERM_GUIDANCE, source_text=source)
        try:
            data = self.chat(LONG_TERM_SYSTEM, prompt)
        except CompressorError as exc:
            self.failures += 1
            log.warning("long-term compression fell back to the model-free compressor: %s", exc)
            return self.fallback.long_term(segment, summary)
        for key, category in _KEY_CATEGORY.items():
            values = data.get(key) or []
            if isinstance(values, str):
                values = [values]
            for value in values:
                text = str(value).strip() if not isinstance(value, dict) else json.dumps(value)
                if text:
                    drafts.append(ReflectionDraft(ReflectionKind.PREFERENCE, text, category,
                                                  said[0].speaker, source="llm"))
        return drafts
