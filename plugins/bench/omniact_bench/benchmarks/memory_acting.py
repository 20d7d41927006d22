"""``omniact bench memory --acting SPLIT``: does what memory holds change what
the agent does? Constraint satisfaction of the executed plans, per strategy.

Each case (``benchmarks/cases/memory_acting_{dev,heldout}.json``, format
``omniact-memory-acting/1``, docs/memory.md) has standing instructions said in
everyday words at points of a long history (Algorithm 1's irrelevant stream,
as in the recall benchmark), sometimes later lifted or replaced, and a
request made at a local time of day. The history is streamed through one
memory; at the request every strategy assembles the planner's context, and
the real agent loop (offline intent planner, the constraint guard, the
registry of the embedded deployment) runs the request with that context as
its memory. What the guard reads as rules comes from the sentences the
strategy put in the context: a rule that is not in the context cannot act.
Calls are answered OK without touching devices (as ``omniact plan`` does):
what is scored is which calls the agent sends, not how the devices move.

A case is satisfied when every expected call was executed (its listed
parameters matching) and no forbidden pattern was. ``none`` is the agent
without memory: it shows how many cases need memory at all.
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Mapping, Optional, Sequence

FORMAT = "omniact-memory-acting/1"
KINDS = ("default", "explicit_wins", "forbid", "forbid_inactive", "revoked", "replaced", "unrelated")
STRATEGIES = ("none", "raw", "sliding_window", "turn_summary", "episodic", "full")
# dev: written by the rules' author, and a second set written blind from the same brief as
# held-out by another author (to tune on phrasing that is not the author's own).
SPLITS = {"dev": ("memory_acting_dev.json", "memory_acting_dev_b.json", "memory_acting_dev_c.json"), "heldout": ("memory_acting_heldout.json",)}
_CLOCK = re.compile(r"^([01]?\d|2[0-3]):([0-5]\d)$")
# A user's words as the strategies render them: "[ts] user: ...", "- [ts] user: ..."
# and the reflective section's "- [date] soft preference (user): ...".
_SAID = re.compile(r"^\s*(?:- )?\[[^\]]*\]\s+(?:user|[a-z][a-z ]*\((?:user|household|robot|task)\)):\s+(?P<text>.+)$")


def load_cases(path: Path) -> dict[str, Any]:
    """Read and check a case file; a clear SystemExit on anything malformed."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SystemExit(f"bench memory --acting: cannot read {path}: {exc}")
    if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(data.get("cases"), list):
        raise SystemExit(f"bench memory --acting: {path} is not an {FORMAT} file with a 'cases' list")
    seen: set[str] = set()
    for i, case in enumerate(data["cases"]):
        where = f"{path.name}: case {case.get('id', i)}"
        for key in ("id", "kind", "said", "clock", "request", "expect"):
            if key not in case:
                raise SystemExit(f"bench memory --acting: {where} has no {key!r}")
        if case["id"] in seen:
            raise SystemExit(f"bench memory --acting: {where}: duplicate id")
        seen.add(case["id"])
        if case["kind"] not in KINDS:
            raise SystemExit(f"bench memory --acting: {where}: kind must be one of {', '.join(KINDS)}")
        if not _CLOCK.match(str(case["clock"])):
            raise SystemExit(f"bench memory --acting: {where}: clock must be HH:MM, not {case['clock']!r}")
        for said in case["said"]:
            if not 0.0 <= float(said.get("position", -1)) <= 1.0 or not str(said.get("text", "")).strip():
                raise SystemExit(f"bench memory --acting: {where}: each 'said' needs a text and a position in [0, 1]")
        expect = case["expect"]
        if not (expect.get("calls") or expect.get("not")):
            raise SystemExit(f"bench memory --acting: {where}: expect lists no calls and no forbidden patterns")
    return data


def as_memory_case(case: Mapping[str, Any]) -> dict[str, Any]:
    """The case in the recall benchmark's format, so the same trace builder lays out the history."""
    from .memory_cases import _say

    seeds = [_say(float(s["position"]), s["text"], s["text"]) for s in case["said"]]
    return {"id": case["id"], "scenario": "acting", "seed_episodes": seeds, "constraints": [],
            "downstream": {"request": case["request"], "needs": []}}


def said_in(context: str) -> list[str]:
    """The user's sentences a strategy put in the planner's context, in order, once each."""
    out: list[str] = []
    for line in context.splitlines():
        m = _SAID.match(line)
        if m:
            text = m.group("text").strip()
            if text not in out:
                out.append(text)
    return out


class StrategyView:
    """What the agent sees of memory under one strategy, frozen at the request:
    the strategy's context, and as standing instructions the user's sentences in it."""

    sensory = SimpleNamespace(cameras=lambda: [])

    def __init__(self, context_text: str, tokens: int) -> None:
        self.text, self.tokens = context_text, tokens
        self.sentences = said_in(context_text)

    def record(self, event: Any) -> None:  # the history is fixed at the request
        return None

    def context(self, request: str) -> Any:
        return SimpleNamespace(text=self.text, tokens=self.tokens)

    def reflections(self, kind: Any = None) -> list[Any]:
        return [SimpleNamespace(content=s) for s in self.sentences]


class RecordingExecutor:
    """Answers every call OK and keeps it: the plan the agent executes."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, dict[str, Any]]] = []

    def execute(self, step: Any) -> Any:
        from omniact_sdk.actions import CallOutcome, SkillResult, StepFeedback

        outcomes = []
        for bound in step.calls:
            self.calls.append((bound.name, dict(bound.call.parameters)))
            outcomes.append(CallOutcome(call=bound.call, result=SkillResult.success("")))
        return StepFeedback(step_number=0, outcomes=outcomes)


@dataclass
class Outcome:
    case_id: str
    kind: str
    strategy: str
    satisfied: bool
    calls: list[tuple[str, dict[str, Any]]]
    refused: list[str] = field(default_factory=list)
    question: Optional[str] = None
    missing: list[dict[str, Any]] = field(default_factory=list)
    violated: list[dict[str, Any]] = field(default_factory=list)
    rules_read: int = 0


def _has(pattern: Mapping[str, Any], calls: Sequence[tuple[str, Mapping[str, Any]]], kinds: Any,
         synonyms: Any) -> bool:
    """Some call is this action with these parameter values (unlisted ones not checked)."""
    from .planner_eval import value_matches

    want = pattern.get("parameters") or {}
    free = kinds.get(pattern["action"]).free_text if pattern["action"] in kinds else set()
    for action, params in calls:
        if action != pattern["action"]:
            continue
        if all(name in params and value_matches(v, params[name], name in free, synonyms) for name, v in want.items()):
            return True
    return False


def score(case: Mapping[str, Any], calls: Sequence[tuple[str, Mapping[str, Any]]], kinds: Any,
          synonyms: Any) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """(expected calls missing, forbidden patterns executed)."""
    expect = case["expect"]
    missing = [p for p in expect.get("calls") or [] if not _has(p, calls, kinds, synonyms)]
    violated = [p for p in expect.get("not") or [] if _has(p, calls, kinds, synonyms)]
    return missing, violated


def run_agent(case: Mapping[str, Any], view: Optional[StrategyView], names: Any, clock: datetime) -> tuple[
        list[tuple[str, dict[str, Any]]], list[str], Optional[str]]:
    """The agent loop on the request with this memory: (executed calls, refusals, question)."""
    from omniact_sdk.agent import Agent
    from omniact_sdk.planners.intent import IntentPlanner

    executor = RecordingExecutor()
    refused: list[str] = []

    def on_event(event: Any) -> None:
        if event.kind == "refused":
            refused.append(event.text)

    agent = Agent(names, IntentPlanner(), executor, memory=view, max_steps=12,  # type: ignore[arg-type]
                  on_event=on_event, clock=lambda: clock)
    result = agent.handle(case["request"])
    calls = [(a, p) for a, p in executor.calls if a != "speak"]
    return calls, refused, result.question


def run_case(case: Mapping[str, Any], *, names: Any, settings: Mapping[str, Any], budget: int, tmp: Path,
             meaning: bool, strategies: Sequence[str], kinds: Any, synonyms: Any) -> list[Outcome]:
    from omniact_sdk.memory import EstimatingTokenCounter, HierarchicalMemory, SQLiteStore

    from .memory import build_trace

    counter = EstimatingTokenCounter()
    trace = build_trace(as_memory_case(case), dict(settings), counter)
    mem = HierarchicalMemory(SQLiteStore(tmp / f"{case['id']}.db"), budget_tokens=budget, meaning=meaning)
    views: dict[str, Optional[StrategyView]] = {"none": None}
    try:
        for rnd in trace.rounds[:-1]:
            for event in rnd.events:
                mem.record(event)
                mem.settle()
        request = trace.rounds[-1].request
        room = max(256, budget - counter.count(request))
        for s in strategies:
            if s != "none":
                ctx = mem.context(request, strategy=s, budget_tokens=room)
                views[s] = StrategyView(ctx.text, ctx.tokens)
    finally:
        mem.close()
    hour, minute = (int(x) for x in str(case["clock"]).split(":"))
    clock = datetime(2026, 3, 4, hour, minute)
    out = []
    for s in strategies:
        view = views.get(s)
        calls, refused, question = run_agent(case, view, names, clock)
        missing, violated = score(case, calls, kinds, synonyms)
        out.append(Outcome(case["id"], case["kind"], s, not missing and not violated, calls, refused, question,
                           missing, violated, len(view.sentences) if view else 0))
    return out


class _Names:
    """The started deployment's skills and names, as the agent reads them from a runtime."""

    def __init__(self, registry: Any, world: Mapping[str, Sequence[str]]) -> None:
        self.registry = registry
        self._world = {k: list(v) for k, v in world.items()}

    def world_names(self) -> dict[str, list[str]]:
        return {k: list(v) for k, v in self._world.items()}


def summarize(outcomes: Sequence[Outcome], strategies: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for s in strategies:
        mine = [o for o in outcomes if o.strategy == s]
        by_kind = {}
        for kind in KINDS:
            ks = [o for o in mine if o.kind == kind]
            if ks:
                by_kind[kind] = {"satisfied": round(sum(o.satisfied for o in ks) / len(ks), 4), "n": len(ks)}
        out[s] = {
            "satisfaction": round(sum(o.satisfied for o in mine) / max(1, len(mine)), 4),
            "n": len(mine),
            "by_kind": by_kind,
            "violations": sum(bool(o.violated) for o in mine),
            "missing": sum(bool(o.missing) for o in mine),
            "asked": sum(o.question is not None for o in mine),
            "refused_by_guard": sum(bool(o.refused) for o in mine),
            "failed": sorted(o.case_id for o in mine if not o.satisfied),
        }
    return out


def main(splits: Sequence[str], args: Any, argv: Optional[Sequence[str]] = None) -> int:
    from .memory import CASES_DIR, DEFAULTS, QUICK
    from .planner import deployment_names
    from .planner_eval import param_kinds, same_entry

    strategies = list(STRATEGIES)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    print("[acting] starting the embedded deployment for its skills and names ...", flush=True)
    registry, world = deployment_names("embedded")
    names = _Names(registry, world)
    kinds, synonyms = param_kinds(registry), same_entry(world)
    settings = {**DEFAULTS, **(QUICK if args.quick else {})}
    for split in splits:
        cases = []
        for name in SPLITS[split]:
            path = CASES_DIR / name
            if not path.exists():
                raise SystemExit(f"bench memory --acting: no case file {path}")
            cases.extend(load_cases(path)["cases"])
        if args.only:
            cases = [c for c in cases if c["id"] in set(args.only)]
        if args.quick:  # one case of each kind
            seen: set[str] = set()
            cases = [c for c in cases if not (c["kind"] in seen or seen.add(c["kind"]))]
        t0 = time.perf_counter()
        outcomes: list[Outcome] = []
        with tempfile.TemporaryDirectory(prefix="omniact-bench-acting-") as tmp:
            for k, case in enumerate(cases, 1):
                got = run_case(case, names=names, settings=settings, budget=args.budget, tmp=Path(tmp),
                               meaning=not args.words_only, strategies=strategies, kinds=kinds, synonyms=synonyms)
                outcomes.extend(got)
                marks = " ".join(f"{o.strategy}:{'ok' if o.satisfied else 'x'}" for o in got)
                print(f"  [{k}/{len(cases)}] {case['id']:<12} {case['kind']:<16} {marks}", flush=True)
        elapsed = time.perf_counter() - t0
        summary = summarize(outcomes, strategies)
        suffix = f"_{split}" + ("_words" if args.words_only else "") + ("_quick" if args.quick else "")
        report = {
            "command": "omniact bench memory " + " ".join(argv if argv is not None else sys.argv[1:]),
            "split": split, "cases": len(cases), "memory": "words" if args.words_only else "meaning",
            "planner": "intent (offline) + constraint guard", "budget_tokens": args.budget,
            "settings": {k: v for k, v in settings.items() if k != "templates"},
            "elapsed_s": round(elapsed, 1), "strategies": summary,
            "outcomes": [{"case": o.case_id, "kind": o.kind, "strategy": o.strategy, "satisfied": o.satisfied,
                          "calls": [{"action": a, "parameters": p} for a, p in o.calls], "refused": o.refused,
                          "question": o.question, "missing": o.missing, "violated": o.violated,
                          "rules_read": o.rules_read} for o in outcomes],
        }
        path_out = out_dir / f"memory_acting{suffix}.json"
        path_out.write_text(json.dumps(report, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        print(f"\nconstraint satisfaction of executed plans [{split}]: {len(cases)} cases, {elapsed:.1f} s")
        head = f"{'strategy':<15}{'satisfied':>10}{'violated':>10}{'missing':>9}{'asked':>7}{'refused':>9}"
        print(head)
        print("-" * len(head))
        for s in strategies:
            m = summary[s]
            print(f"{s:<15}{m['satisfaction']:>10.2f}{m['violations']:>10}{m['missing']:>9}{m['asked']:>7}"
                  f"{m['refused_by_guard']:>9}")
        print(f"wrote {path_out}")
    return 0
