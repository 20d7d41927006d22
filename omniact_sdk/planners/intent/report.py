"""The final spoken report, composed only from what execution returned: result
codes, result data and the monitor's ``state_update``; never from what the
plan intended ("the umbrella is not at the entrance" needs an observation that
lists what is visible there)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional

from ...actions import ActionType, CallOutcome, Domain, SkillCall

if TYPE_CHECKING:
    from ...skills import Skill

MAX_REPORT_CHARS = 1900
_SEEN_KEYS = ("visible_objects", "objects_visible", "visible", "objects", "detected", "detections", "items_seen")
_TEXT_KEYS = ("answer", "summary", "description", "caption", "scene", "forecast", "report", "text", "result",
              "steps", "items", "results", "content", "state", "value")
_OBJECT_KEYS = ("item_name", "item", "object", "target")


@dataclass
class ItemRecord:
    """One planned call and what happened to it."""

    clause: str
    skill: "Skill"
    call: SkillCall
    context: dict[str, Any] = field(default_factory=dict)
    status: str = "pending"  # pending | done | failed | skipped | unverified
    attempts: int = 0
    outcome: Optional[CallOutcome] = None
    error: str = ""
    reason: str = ""  # why it was skipped
    location: str = ""  # where the robot was when it ran (for observations)


def is_informational(skill: "Skill") -> bool:
    """Sense actions and lookups: their results are what the user wants to hear (the skill says)."""
    own = getattr(skill, "is_informational", None)
    if callable(own):
        return bool(own())
    declared = getattr(skill, "informational", None)
    return bool(declared) if declared is not None else ActionType(skill.action_type) is ActionType.SENSE


def _words(name: str) -> str:
    return name.replace("_", " ")


def label(skill: "Skill") -> str:
    """What the report calls the source of a skill's results ("the weather service")."""
    own = getattr(skill, "label", None)
    return own() if callable(own) else "the " + _words(skill.name)


def describe_item(item: ItemRecord) -> str:
    """A short verb phrase for an item's call, as its skill phrases it ("go to the entrance")."""
    own = getattr(item.skill, "describe", None)
    if callable(own):
        return str(own(dict(item.call.parameters)))
    args = ", ".join(f"{v}" for v in item.call.parameters.values() if v not in (None, "", "none"))
    return _words(item.call.action) + (f" ({args})" if args else "")


def _compact(value: Any, limit: int = 240) -> str:
    if isinstance(value, (list, tuple)):
        shown = [(_compact(v, 60)) for v in value[:6]]
        text = "; ".join(s for s in shown if s) + ("; ..." if len(value) > 6 else "")
    elif isinstance(value, dict):
        for key in _TEXT_KEYS + ("name", "title", "label"):
            if key in value and value[key] not in (None, "", [], {}):
                return _compact(value[key], limit)
        text = ", ".join(f"{_words(str(k))} {_compact(v, 40)}" for k, v in list(value.items())[:4])
    else:
        text = str(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _data_text(data: dict[str, Any]) -> str:
    for key in _TEXT_KEYS:
        if key in data and data[key] not in (None, "", [], {}):
            return _compact(data[key])
    usable = {k: v for k, v in data.items() if not k.startswith("_") and v not in (None, "", [], {})}
    if usable:
        return _compact(usable)
    return ""


def _seen(data: dict[str, Any]) -> Optional[list[str]]:
    for key in _SEEN_KEYS:
        if key in data and isinstance(data[key], (list, tuple)):
            names = []
            for entry in data[key]:
                if isinstance(entry, str):
                    names.append(entry)
                elif isinstance(entry, dict):
                    label = entry.get("name") or entry.get("label") or entry.get("object")
                    if label:
                        names.append(str(label))
            return names
    return None


def _norm(name: str) -> str:
    n = name.lower().replace("-", " ").replace("_", " ").strip()
    return re.sub(r"(es|s)$", "", n) if len(n) > 3 else n


def _where(location: str) -> str:
    return f"at the {location}" if location else "here"


def _observation_sentence(item: ItemRecord, known_objects: set[str]) -> str:
    assert item.outcome is not None
    result = item.outcome.result
    data = result.data
    target = str(next((item.call.parameters[k] for k in _OBJECT_KEYS if item.call.parameters.get(k)), ""))
    where = _where(item.location)
    for key in ("present", "found", "visible"):
        if isinstance(data.get(key), bool) and target:
            return f"The {target} is {'' if data[key] else 'not '}{where}."
    seen = _seen(data)
    if seen is not None and target and _norm(target) in known_objects:
        present = _norm(target) in {_norm(s) for s in seen}
        return f"The {target} is {'' if present else 'not '}{where}."
    text = item.outcome.state_update.strip() or _data_text(data)
    if seen is not None and not text:
        text = ("I can see " + ", ".join(seen[:8])) if seen else "I can see nothing of note"
    if text:
        prefix = f"At the {item.location}" if item.location else "I observed"
        return f"{prefix}: {text.rstrip('.')}."
    return f"I looked {where}, but the observation returned no details."


def _tool_sentence(item: ItemRecord) -> str:
    assert item.outcome is not None
    result = item.outcome.result
    data = result.data
    keyed = any(data.get(k) not in (None, "", [], {}) for k in _TEXT_KEYS)
    # The tool's own sentence beats a dump of its fields ("Berlin, Germany: 52.52000, 13.40500").
    text = _data_text(data) if keyed else (result.message or _data_text(data))
    name = label(item.skill)
    if not text:
        return f"{name} returned no details."
    return f"From {name}: {text.rstrip('.')}."


def _done_sentence(item: ItemRecord) -> str:
    assert item.outcome is not None
    if item.outcome.state_update.strip():
        return item.outcome.state_update.strip().rstrip(".") + "."
    return f"Done: {describe_item(item)}."


def compose_report(items: list[ItemRecord], known_objects: set[str], *, include_done: bool = True) -> str:
    """The user-facing summary of what was observed and what could not be done."""
    sentences: list[str] = []
    for item in items:
        if item.status == "done" and item.outcome is not None:
            if ActionType(item.skill.action_type) is ActionType.SENSE:
                sentences.append(_observation_sentence(item, known_objects))
            elif is_informational(item.skill):
                sentences.append(_tool_sentence(item))
            elif include_done and not (ActionType(item.skill.action_type) is ActionType.TALK):
                sentences.append(_done_sentence(item))
        elif item.status == "failed":
            tries = f" after {item.attempts} attempts" if item.attempts > 1 else ""
            detail = item.error.rstrip(".") if item.error else "it failed"
            sentences.append(f"I could not {describe_item(item)}{tries}: {detail}.")
        elif item.status == "skipped":
            sentences.append(f"I did not {describe_item(item)} because {item.reason}.")
        elif item.status == "unverified":
            sentences.append(f"I tried to {describe_item(item)} but got no confirmation.")
    text = " ".join(s[0].upper() + s[1:] for s in sentences if s) or "There is nothing to report."
    return text if len(text) <= MAX_REPORT_CHARS else text[: MAX_REPORT_CHARS - 3] + "..."


def is_physical(skill: "Skill") -> bool:
    return Domain(skill.domain) is Domain.PHYSICAL
