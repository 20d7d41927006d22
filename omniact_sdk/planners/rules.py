"""Standing instructions from memory as typed rules, and the guard that keeps
every planner to them.

What a user said once ("I like the living room light at 30 %", "no music
after 22:00", "never turn on the air conditioner") is stored by memory as a
preference or constraint. :func:`compile_rules` reads those sentences with the
same meaning parser the intent planner uses and turns the ones it understands
into rules over skill calls (how: :mod:`omniact_sdk.planners.rule_reading`):

- a **default** fills a parameter the request leaves open: a later "turn on
  the living room light" sets 30 %;
- a **prohibition** refuses a call that matches it, optionally only within a
  time of day ("after 22:00", "before 7 am") or past a limit ("never above 50").

:class:`ConstraintGuard` applies both to the calls of any planner before they
run (the agent loop calls it), and says which rule refused a call and why.
A sentence it cannot read becomes no rule: it stays in the planner's memory
context as text, as before.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from datetime import datetime
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Optional, Sequence

if TYPE_CHECKING:
    from ..actions import SkillCall
    from .intent.semantic import SemanticParser

__all__ = ["Rule", "compile_rules", "ConstraintGuard", "Verdict"]

_STOPPING = frozenset({"off", "stop", "pause"})  # defaults are for calls that start something


@dataclass(frozen=True)
class Rule:
    """``kind`` is ``default``, ``forbid`` or ``routine``; ``when`` the parameters a call must have
    for the rule to apply; ``values`` what a default fills; ``text`` the user's words."""

    kind: str
    skill: str
    when: Mapping[str, Any]
    values: Mapping[str, Any] = field(default_factory=dict)
    text: str = ""
    after: Optional[int] = None   # minutes since midnight: applies from then on
    before: Optional[int] = None  # minutes since midnight: applies until then
    #: A ban on amounts past a limit: {"option_text": (">", 50.0)} ("never above fifty").
    limits: Mapping[str, tuple[str, float]] = field(default_factory=dict)
    #: A ban on a modifier ("don't put the fan on high"): the guard drops these parameters
    #: from a matching call and runs the rest ("cool to 23" still cools), instead of refusing it.
    drops: tuple[str, ...] = ()
    #: A ``routine``: the user's phrase ("movie night") and the calls it stands for, as
    #: (skill, sorted parameter items) pairs (:mod:`omniact_sdk.planners.routines`).
    trigger: str = ""
    calls: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()

    def matches(self, call: "SkillCall") -> bool:
        if call.action != self.skill:
            return False
        params = call.parameters
        if not all(_same(params.get(k), v) for k, v in self.when.items()):
            return False
        for name, (op, limit) in self.limits.items():
            value = _amount(params.get(name))
            if value is None or not (value > limit if op == ">" else value < limit):
                return False
        return True

    def active(self, now: datetime) -> bool:
        minute = now.hour * 60 + now.minute
        if self.after is not None and self.before is not None and self.after > self.before:
            return minute >= self.after or minute < self.before  # a window across midnight
        if self.after is not None and minute < self.after:
            return False
        if self.before is not None and minute >= self.before:
            return False
        return True


def _amount(value: Any) -> Optional[float]:
    """The number in a parameter: 65, 65.0 or "65°C"."""
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, (int, float)):
        return float(value)
    m = re.search(r"-?\d+(?:[.,]\d+)?", str(value))
    return float(m.group(0).replace(",", ".")) if m else None


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return str(a or "").strip().lower() == str(b or "").strip().lower()
    return bool(a == b)


# Words that say a call must not happen. Not "off" or "stop": "the lights off at
# night, please" is a wish for an off call, not a ban on the light.
def compile_rules(sentences: Iterable[str], parser: "SemanticParser", *, reader: Any = None) -> list[Rule]:
    """Rules from the user's standing instructions, read in the order they were
    said (see :mod:`omniact_sdk.planners.rule_reading`)."""
    from .rule_reading import read_rules

    return read_rules(sentences, parser, reader=reader)


@dataclass
class Verdict:
    call: "SkillCall"
    refused_by: Optional[Rule] = None
    filled_by: list[Rule] = field(default_factory=list)
    dropped_by: list[Rule] = field(default_factory=list)  # bans on a modifier the call was run without

    @property
    def message(self) -> str:
        if self.refused_by is None:
            return ""
        return f"not done: it goes against what you told me (\"{self.refused_by.text}\")"


class ConstraintGuard:
    """Fills defaults into, and refuses prohibited, calls of any planner."""

    def __init__(self, rules: Sequence[Rule], *, clock: Any = None,
                 similar: Optional[Callable[[str, str], float]] = None) -> None:
        self.rules = list(rules)
        self.clock = clock or datetime.now
        self.similar = similar  # meaning similarity of two texts, for routines; None: routines unused

    def routine(self, request: str, *, sure: bool = False) -> list[tuple[str, dict[str, Any]]]:
        """The calls of the routine ``request`` means (its trigger phrase), or []; ``sure``
        asks for a closer match (to override a reading the planner made)."""
        from .routines import MATCH_SCORE, SURE_SCORE, match_routine

        now = self.clock()
        routines = [r for r in self.rules if r.kind == "routine" and r.active(now)]
        if not routines or self.similar is None:
            return []
        rule = match_routine(request, routines, self.similar, at_least=SURE_SCORE if sure else MATCH_SCORE)
        return [(skill, dict(params)) for skill, params in rule.calls] if rule is not None else []

    def standing(self, skill: str, params: Mapping[str, Any]) -> dict[str, Any]:
        """What the active defaults give a call of ``skill`` with these parameters so far
        (for a planner to fill a value the request leaves open before it asks)."""
        now = self.clock()
        out: dict[str, Any] = {}
        for rule in self.rules:
            if rule.kind == "default" and rule.skill == skill and rule.active(now) and \
                    all(_same(params.get(k), v) for k, v in rule.when.items()):
                out.update({k: v for k, v in rule.values.items() if k not in params})
        return out

    def check(self, call: "SkillCall", *, said: Iterable[str] = ()) -> Verdict:
        now = self.clock()
        verdict = Verdict(call=call)
        for rule in self.rules:
            if rule.kind == "forbid" and rule.active(now) and rule.matches(call):
                if rule.drops and any(k not in rule.drops for k in call.parameters):
                    call = call.model_copy(update={"parameters": {k: v for k, v in call.parameters.items()
                                                                  if k not in rule.drops}})
                    verdict.call, verdict.dropped_by = call, verdict.dropped_by + [rule]
                    continue
                verdict.refused_by = rule
                return verdict
        params = dict(call.parameters)
        explicit = set(said) | {k for k, v in params.items() if v not in (None, "", "none")}
        stopping = any(str(v).lower() in _STOPPING for v in params.values() if isinstance(v, str))
        for rule in self.rules:
            if rule.kind != "default" or stopping or not rule.active(now) or not rule.matches(call):
                continue
            fresh = {k: v for k, v in rule.values.items() if k not in explicit}
            if fresh:
                params.update(fresh)
                explicit |= set(fresh)
                verdict.filled_by.append(rule)
        if verdict.filled_by:
            verdict.call = call.model_copy(update={"parameters": params})
        return verdict
