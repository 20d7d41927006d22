"""Standing instructions from memory as typed rules, and the guard that keeps
every planner to them.

What a user said once ("I like the living room light at 30 %", "no music
after 22:00", "never turn on the air conditioner") is stored by memory as a
preference or constraint. :func:`compile_rules` reads those sentences with the
same meaning parser the intent planner uses and turns the ones it understands
into rules over skill calls:

- a **default** fills a parameter the request leaves open: a later "turn on
  the living room light" sets 30 %;
- a **prohibition** refuses a call that matches it, optionally only within a
  time of day ("after 22:00", "before 7 am").

:class:`ConstraintGuard` applies both to the calls of any planner before they
run (the agent loop calls it), and says which rule refused a call and why.
A sentence it cannot read becomes no rule: it stays in the planner's memory
context as text, as before.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from datetime import datetime
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Optional, Sequence

if TYPE_CHECKING:
    from ..actions import SkillCall
    from .intent.semantic import SemanticParser

log = logging.getLogger("omniact.planners.rules")

__all__ = ["Rule", "compile_rules", "ConstraintGuard", "Verdict"]

_NEGATIVE = re.compile(r"^\s*(?:please\s+)?(?:never|don't|do not|dont|no|stop|avoid|not)\b\s*(?:ever\s+)?", re.I)
_POSITIVE = re.compile(r"^\s*(?:i(?:'d)? (?:like|love|prefer|want)|we (?:like|prefer|want)|always|from now on,?|"
                       r"by default,?|usually|please always)\b\s*", re.I)
_TIME = re.compile(r"\b(after|before|past)\s+(\d{1,2})(?::(\d{2}))?\s*(am|pm|a\.m\.|p\.m\.|o'clock|h)?\b", re.I)


@dataclass(frozen=True)
class Rule:
    """``kind`` is ``default`` or ``forbid``; ``when`` the parameters a call must have
    for the rule to apply; ``values`` what a default fills; ``text`` the user's words."""

    kind: str
    skill: str
    when: Mapping[str, Any]
    values: Mapping[str, Any] = field(default_factory=dict)
    text: str = ""
    after: Optional[int] = None   # minutes since midnight: applies from then on
    before: Optional[int] = None  # minutes since midnight: applies until then

    def matches(self, call: "SkillCall") -> bool:
        if call.action != self.skill:
            return False
        params = call.parameters
        return all(_same(params.get(k), v) for k, v in self.when.items())

    def active(self, now: datetime) -> bool:
        minute = now.hour * 60 + now.minute
        if self.after is not None and self.before is not None and self.after > self.before:
            return minute >= self.after or minute < self.before  # a window across midnight
        if self.after is not None and minute < self.after:
            return False
        if self.before is not None and minute >= self.before:
            return False
        return True


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return str(a or "").strip().lower() == str(b or "").strip().lower()
    return bool(a == b)


def _minutes(hour: str, minute: Optional[str], suffix: Optional[str]) -> int:
    h, m = int(hour) % 24, int(minute or 0)
    s = (suffix or "").lower().replace(".", "")
    if s == "pm" and h < 12:
        h += 12
    if s == "am" and h == 12:
        h = 0
    return h * 60 + m


def compile_rules(sentences: Iterable[str], parser: "SemanticParser") -> list[Rule]:
    """Rules from the user's standing instructions; what cannot be read is skipped."""
    rules: list[Rule] = []
    for sentence in sentences:
        try:
            rule = _compile_one(sentence, parser)
        except Exception:  # a sentence must never break planning
            log.debug("could not read a rule from %r", sentence, exc_info=True)
            rule = None
        if rule is not None:
            rules.append(rule)
    return rules


def _compile_one(sentence: str, parser: "SemanticParser") -> Optional[Rule]:
    text = sentence.strip().rstrip(".!")
    after = before = None
    for m in _TIME.finditer(text):
        minutes = _minutes(m.group(2), m.group(3), m.group(4))
        if m.group(1).lower() in ("after", "past"):
            after = minutes
        else:
            before = minutes
    body = _TIME.sub(" ", text)
    negative = bool(_NEGATIVE.match(body))
    body = _NEGATIVE.sub("", body) if negative else _POSITIVE.sub("", body)
    if not negative and body == text:
        return None  # neither a preference nor a prohibition
    parse = parser.parse(body)
    if parse is None or parse.problem or len(parse.matches) != 1:
        return None
    match = parse.matches[0]
    fields = parser.fields[parse.skill.name]
    when: dict[str, Any] = {}
    values: dict[str, Any] = {}
    for name, value in match.slots.items():
        spec = fields.get(name)
        if spec is None:
            continue
        # Names and modes say which calls the rule is about; amounts are what it sets.
        if spec.kind in ("enum", "boolean") or spec.vocabulary or negative:
            when[name] = value
        else:
            values[name] = value
    if negative:
        return Rule("forbid", parse.skill.name, when, {}, sentence.strip(), after, before)
    if not values:
        return None  # "I like the living room light" names no value to default
    return Rule("default", parse.skill.name, when, values, sentence.strip(), after, before)


@dataclass
class Verdict:
    call: "SkillCall"
    refused_by: Optional[Rule] = None
    filled_by: list[Rule] = field(default_factory=list)

    @property
    def message(self) -> str:
        if self.refused_by is None:
            return ""
        return f"not done: it goes against what you told me (\"{self.refused_by.text}\")"


class ConstraintGuard:
    """Fills defaults into, and refuses prohibited, calls of any planner."""

    def __init__(self, rules: Sequence[Rule], *, clock: Any = None) -> None:
        self.rules = list(rules)
        self.clock = clock or datetime.now

    def check(self, call: "SkillCall", *, said: Iterable[str] = ()) -> Verdict:
        now = self.clock()
        verdict = Verdict(call=call)
        for rule in self.rules:
            if rule.kind == "forbid" and rule.active(now) and rule.matches(call):
                verdict.refused_by = rule
                return verdict
        params = dict(call.parameters)
        explicit = set(said) | {k for k, v in params.items() if v not in (None, "", "none")}
        for rule in self.rules:
            if rule.kind != "default" or not rule.active(now) or not rule.matches(call):
                continue
            fresh = {k: v for k, v in rule.values.items() if k not in explicit}
            if fresh:
                params.update(fresh)
                explicit |= set(fresh)
                verdict.filled_by.append(rule)
        if verdict.filled_by:
            verdict.call = call.model_copy(update={"parameters": params})
        return verdict
