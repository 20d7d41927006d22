"""Scoring a planner on labelled requests: exact plans, wrong actions, questions.

A case file (``benchmarks/data/planner/*.json``) lists requests with the calls
a correct agent makes (``expect: "act"``) or none (``expect: "ask"``: it must
ask or refuse). Each case ends in one outcome:

- ``exact``: the planned calls are the expected ones, in order;
- ``asked``: the planner asked before making any call;
- ``incomplete``: every planned call is right but some expected ones are missing;
- ``wrong``: a planned call is not the expected one (wrong skill, wrong or
  extra parameter value), or the planner acted on an ``ask`` case.

Comparison rules: the planner's own final ``speak`` report is not a call of the
plan; names compare case- and article-insensitively; free-text parameters
(strings with no enum and no world vocabulary) compare loosely (token-set
similarity >= 80, so "the laundry is done" == "laundry is done"); a parameter
the case does not list must be absent or left at its default; any value may be
``{"any_of": [...]}``.
"""

from __future__ import annotations

import json
import re
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence

if TYPE_CHECKING:
    from omniact_sdk.skills import SkillRegistry

OUTCOMES = ("exact", "asked", "incomplete", "wrong")
_ARTICLES = re.compile(r"\b(the|a|an|my|our)\b")


def load_cases(path: Path) -> list[dict[str, Any]]:
    data = json.loads(Path(path).read_text("utf-8"))
    cases = data["cases"] if isinstance(data, dict) else data
    for c in cases:
        if c.get("expect") not in ("act", "ask"):
            raise ValueError(f"{path}: case {c.get('id')}: expect must be 'act' or 'ask'")
    return cases


def _norm(value: Any) -> Any:
    if isinstance(value, str):
        t = value.lower().replace("_", " ").replace("-", " ")
        t = _ARTICLES.sub(" ", re.sub(r"[^\w%°. ]", " ", t))
        return " ".join(t.split())
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, (int, float)):
        return float(value)
    return value


def _loose(a: str, b: str) -> bool:
    try:
        from rapidfuzz import fuzz

        return fuzz.token_set_ratio(a, b) >= 80
    except ImportError:  # pragma: no cover
        import difflib

        return difflib.SequenceMatcher(None, " ".join(sorted(a.split())), " ".join(sorted(b.split()))).ratio() >= 0.8


@dataclass
class ParamKinds:
    """Which parameters of a skill are free text, and their defaults."""

    free_text: set[str] = field(default_factory=set)
    defaults: dict[str, Any] = field(default_factory=dict)


def param_kinds(registry: "SkillRegistry") -> dict[str, ParamKinds]:
    from omniact_sdk.planners.intent.fields import skill_fields

    out: dict[str, ParamKinds] = {}
    for skill in registry:
        kinds = ParamKinds()
        for name, spec in skill_fields(skill).items():
            if spec.kind == "text" and not spec.vocabulary:
                kinds.free_text.add(name)
        for name, info in getattr(skill.Params, "model_fields", {}).items():
            if not info.is_required():
                kinds.defaults[name] = info.default
        out[skill.name] = kinds
    return out


def same_entry(world: Mapping[str, Sequence[str]]) -> dict[str, frozenset[str]]:
    """Every name -> all names of its world entry: "water heater" and its
    canonical "water heater target temperature" are one device."""
    out: dict[str, frozenset[str]] = {}
    for key, entries in world.items():
        if key in ("located", "options"):
            continue
        for entry in entries:
            names = frozenset(_norm(n) for n in entry.split("|") if n.strip())
            for n in names:
                out[n] = out.get(n, frozenset()) | names
    return out


def value_matches(expected: Any, got: Any, free_text: bool,
                  synonyms: Optional[Mapping[str, frozenset[str]]] = None) -> bool:
    if isinstance(expected, dict) and "any_of" in expected:
        return any(value_matches(e, got, free_text, synonyms) for e in expected["any_of"])
    e, g = _norm(expected), _norm(got)
    if isinstance(e, str) and isinstance(g, str):
        if e == g or (synonyms is not None and g in synonyms.get(e, ())):
            return True
        return free_text and bool(e) and bool(g) and _loose(e, g)
    if isinstance(e, float) and isinstance(g, str):
        try:
            return float(g) == e
        except ValueError:
            return False
    return e == g


def _default_like(value: Any, default: Any) -> bool:
    return value in (None, "", "none") or value == default


def call_matches(expected: Mapping[str, Any], action: str, params: Mapping[str, Any],
                 kinds: Mapping[str, ParamKinds], synonyms: Optional[Mapping[str, frozenset[str]]] = None) -> bool:
    if expected["action"] != action:
        return False
    k = kinds.get(action, ParamKinds())
    want = expected.get("parameters") or {}
    for name, value in want.items():
        if name not in params:
            if _default_like(value, k.defaults.get(name)):
                continue
            return False
        if not value_matches(value, params[name], name in k.free_text, synonyms):
            return False
    for name, value in params.items():
        if name not in want and not _default_like(value, k.defaults.get(name)):
            return False
    return True


def classify(case: Mapping[str, Any], calls: Sequence[tuple[str, Mapping[str, Any]]], asked: bool,
             kinds: Mapping[str, ParamKinds], synonyms: Optional[Mapping[str, frozenset[str]]] = None) -> str:
    expected = list(case.get("calls") or [])
    if not any(e["action"] == "speak" for e in expected):
        calls = [c for c in calls if c[0] != "speak"]
    if case["expect"] == "ask":
        return "asked" if not calls else "wrong"
    for i, (action, params) in enumerate(calls):
        if i >= len(expected) or not call_matches(expected[i], action, params, kinds, synonyms):
            return "wrong"
    if len(calls) == len(expected) and not asked:
        return "exact"
    return "asked" if not calls else "incomplete"


@dataclass
class CaseResult:
    id: str
    request: str
    expect: str
    outcome: str
    seconds: float
    calls: list[dict[str, Any]]
    question: Optional[str]
    styles: list[str]


def evaluate_planner(make_planner: Any, cases: Sequence[Mapping[str, Any]], registry: "SkillRegistry",
                     world: Mapping[str, Sequence[str]], *, memory_context: str = "",
                     progress: Any = None) -> list[CaseResult]:
    """Plan every case with a fresh planner (dry run) and classify the result."""
    from omniact_sdk.planners.dry_run import dry_run
    from omniact_sdk.planners.errors import PlannerError

    kinds = param_kinds(registry)
    synonyms = same_entry(world)
    out: list[CaseResult] = []
    planner = make_planner()
    for n, case in enumerate(cases):
        planner.reset()
        t = time.perf_counter()
        try:
            result = dry_run(planner, case["request"], registry, world=world, memory_context=memory_context)
            calls = [(c.action, dict(c.parameters)) for c in result.calls]
            question = result.question
        except (PlannerError, ValueError) as exc:
            calls, question = [], f"error: {exc}"
        dt = time.perf_counter() - t
        outcome = classify(case, calls, question is not None, kinds, synonyms)
        out.append(CaseResult(id=str(case.get("id", n)), request=case["request"], expect=case["expect"],
                              outcome=outcome, seconds=dt, calls=[{"action": a, "parameters": p} for a, p in calls],
                              question=question, styles=list(case.get("style") or [])))
        if progress is not None:
            progress(n + 1, len(cases))
    return out


def summarize(results: Sequence[CaseResult]) -> dict[str, Any]:
    n = len(results)
    counts = {o: sum(r.outcome == o for r in results) for o in OUTCOMES}
    act = [r for r in results if r.expect == "act"]
    ask = [r for r in results if r.expect == "ask"]
    times = sorted(r.seconds for r in results) or [0.0]
    return {
        "cases": n, "act_cases": len(act), "ask_cases": len(ask),
        "exact_plan_rate": counts["exact"] / max(1, len(act)),
        "wrong_action_rate": counts["wrong"] / max(1, n),
        "ask_rate": counts["asked"] / max(1, n),
        "refusal_correct_rate": sum(r.outcome == "asked" for r in ask) / max(1, len(ask)),
        "incomplete_rate": counts["incomplete"] / max(1, n),
        "median_ms": 1000 * statistics.median(times), "p95_ms": 1000 * times[int(0.95 * (len(times) - 1))],
        "counts": counts,
    }
