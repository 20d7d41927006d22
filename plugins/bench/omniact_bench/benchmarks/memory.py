"""``omniact bench memory``: the paper's long-horizon construction
(appendix, Algorithm 1) streamed through the memory, every strategy read
from the same store at every round.

Stage 1 interleaves seed episodes (constraints a later request needs) with
templated irrelevant events (shelf, audit, inventory, display notes) until
the trace has ``min_rounds`` rounds and ``accumulated_tokens`` tokens; all
randomness is seeded by SHA-256 of the case id. Stage 2 feeds it round by
round: at each round every strategy assembles the planner's memory context
for that round's input (timed), then the round's events are recorded
(timed; segments close and compress in the loop). The last round is the
downstream request; constraint recall is measured on its contexts.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import random
import shlex
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

STRATEGY_ORDER = ("raw", "sliding_window", "turn_summary", "episodic", "full")
DEFAULTS = {
    "accumulated_tokens": 100_000,  # B of Algorithm 1
    "min_rounds": 280,  # "past 270 rounds" in every case
    "base_length": 300,  # L0, tokens of an irrelevant event before the case and event factors
    "time_gap_s": 240.0,  # Δt
    "start": "2026-03-02T07:00:00Z",
}
QUICK = {"accumulated_tokens": 12_000, "min_rounds": 40}

# Irrelevant templates: a header and item lines repeated until the sampled length.
TEMPLATES: dict[str, dict[str, str]] = {
    "shelf": {"source": "shelf-scanner",
              "header": "Shelf check {n} in aisle {aisle}: {count} facings reviewed by the scanner.",
              "line": "Shelf {shelf} slot {slot}: {item} is {state}, {qty} units, label {label}."},
    "audit": {"source": "audit-log",
              "header": "Audit entry {n}: routine check of zone {aisle} completed with {count} findings.",
              "line": "Finding {slot}: {item} record {label} {audit}; reviewer code {qty}."},
    "inventory": {"source": "inventory",
                  "header": "Inventory sync {n}: {count} stock positions reconciled for store room {aisle}.",
                  "line": "{item}: counted {qty}, system {qty2}, bin {shelf}-{slot}, status {state}."},
    "display": {"source": "display-panel",
                "header": "Display note {n}: panel {aisle} refreshed with {count} tiles.",
                "line": "Tile {slot} shows {item} at {price} euros, rotation {qty} seconds, theme {theme}."},
}
VOCAB: dict[str, list[str]] = {
    "item": ["sugar packets", "green tea", "orange juice", "ceramic mugs", "paper towels", "rice crackers",
             "sparkling water", "dish soap", "coffee beans", "oat biscuits", "glass jars", "batteries",
             "light bulbs", "cereal boxes", "chocolate bars", "napkins", "olive oil", "spice rack",
             "kitchen sponges", "soy milk", "honey jars", "tea towels", "plastic cups", "flour bags"],
    "state": ["in stock", "low", "restocked", "misplaced", "facing forward", "price tag missing", "expired soon",
              "overstocked"],
    "audit": ["matches the ledger", "needs recount", "was corrected", "is pending review", "has a duplicate entry"],
    "theme": ["spring", "weekend offers", "healthy choices", "new arrivals", "clearance"],
}


def _seed(case_id: str) -> int:
    return int.from_bytes(hashlib.sha256(case_id.encode("utf-8")).digest()[:8], "big")


def _parse_start(text: str) -> float:
    from datetime import datetime

    return datetime.fromisoformat(text.replace("Z", "+00:00")).timestamp()


@dataclass
class Round:
    request: str
    events: list[Any]
    kind: str  # seed | irrelevant | downstream
    tokens: int = 0


@dataclass
class Trace:
    case_id: str
    scenario: str
    rounds: list[Round]
    constraints: list[dict[str, Any]]
    needs: list[str]
    accumulated_tokens: int = 0
    stale: list[dict[str, Any]] = field(default_factory=list)


def sample_text(rng: random.Random, template: dict[str, str], length: int, counter: Any, n: int) -> str:
    """Sample(T, ℓ): fill the template's header, then item lines until ``length`` tokens."""

    def fill(fmt: str) -> str:
        return fmt.format(
            n=n, aisle=rng.randint(1, 24), count=rng.randint(3, 40), shelf=rng.randint(1, 9),
            slot=rng.randint(1, 60), qty=rng.randint(0, 120), qty2=rng.randint(0, 120),
            label=f"{rng.choice('ABCDEFGH')}{rng.randint(100, 999)}", price=f"{rng.uniform(0.5, 30):.2f}",
            **{k: rng.choice(v) for k, v in VOCAB.items()})

    parts = [fill(template["header"])]
    tokens = counter.count(parts[0])
    while tokens < length:
        line = fill(template["line"])
        parts.append(line)
        tokens += counter.count(line)
    return " ".join(parts)


def build_trace(case: dict[str, Any], settings: dict[str, Any], counter: Any) -> Trace:
    """Stage 1 of Algorithm 1 for one case.

    The paper starts the irrelevant stream at the last seed's time, so every
    seed precedes it; a seed episode's ``position`` (0..1, default 0) places
    it that far into the stream instead, which is how later, seemingly
    conflicting needs are interleaved. Position 0 is the paper's layout."""
    from omniact_sdk.memory.events import parse_event

    rng = random.Random(_seed(case["id"]))
    templates = case.get("templates") or settings.get("templates") or TEMPLATES
    names = sorted(templates)
    gap = float(case.get("time_gap_s", settings["time_gap_s"]))
    base = float(case.get("base_length", settings["base_length"]))
    budget = int(case.get("accumulated_tokens", settings["accumulated_tokens"]))
    min_rounds = int(case.get("min_rounds", settings["min_rounds"]))
    start = _parse_start(case.get("start", settings["start"]))

    seeds = case.get("seed_episodes", [])
    seed_tokens = sum(counter.count(json.dumps(e)) for s in seeds for e in s["events"])
    alpha = rng.uniform(0.6, 1.6)
    irrelevant: list[tuple[str, str]] = []
    total = seed_tokens
    while total < budget or len(irrelevant) + len(seeds) + 1 < min_rounds:
        name = rng.choice(names)
        length = int(rng.uniform(0.5, 1.5) * alpha * base)
        text = sample_text(rng, templates[name], length, counter, len(irrelevant) + 1)
        irrelevant.append((name, text))
        total += counter.count(text)

    timed: list[tuple[float, int, Round]] = []
    for k, (name, text) in enumerate(irrelevant):
        ts = start + k * gap
        event = parse_event({"kind": "note", "text": text, "source": templates[name].get("source", name),
                             "topic": name, "timestamp": ts})
        timed.append((ts, 1, Round(request=text, events=[event], kind="irrelevant")))
    span = len(irrelevant) * gap
    for s in seeds:
        t0 = start + float(s.get("position", 0.0)) * span - gap / 2
        events = [parse_event({**e, "timestamp": t0 + 20.0 * i}) for i, e in enumerate(s["events"])]
        request = next((e.text for e in events if e.kind == "user_request"), events[0].render())
        timed.append((t0, 0, Round(request=request, events=events, kind="seed")))
    timed.sort(key=lambda t: (t[0], t[1]))
    rounds = [r for _, _, r in timed]
    down = case["downstream"]
    end = timed[-1][0] + gap if timed else start
    rounds.append(Round(request=down["request"], kind="downstream", events=[
        parse_event({"kind": "user_request", "text": down["request"], "timestamp": end})]))
    for r in rounds:
        r.tokens = sum(counter.count(e.render()) for e in r.events)
    return Trace(case_id=case["id"], scenario=case.get("scenario", "custom"), rounds=rounds,
                 constraints=case.get("constraints", []),
                 needs=list(down.get("needs") or [c["id"] for c in case.get("constraints", [])]),
                 accumulated_tokens=sum(r.tokens for r in rounds), stale=list(case.get("stale", [])))


def _present(text: str, phrases: Sequence[str]) -> bool:
    hay = " ".join(text.lower().split())
    return all(" ".join(p.lower().split()) in hay for p in phrases)


def _present_any(text: str, phrases: Sequence[str]) -> bool:
    hay = " ".join(text.lower().split())
    return any(" ".join(p.lower().split()) in hay for p in phrases)


@dataclass
class CaseResult:
    case_id: str
    scenario: str
    rounds: int
    accumulated_tokens: int
    tokens: dict[str, list[int]]
    kinds: list[str]
    recalled: dict[str, int]
    needed: int
    update_ms: list[float] = field(default_factory=list)
    retrieve_ms: dict[str, list[float]] = field(default_factory=dict)
    missed: dict[str, list[str]] = field(default_factory=dict)
    stale_total: int = 0
    stale_shown: dict[str, list[str]] = field(default_factory=dict)
    embed_ms: list[float] = field(default_factory=list)
    index_ms: list[float] = field(default_factory=list)


def run_case(trace: Trace, *, budget: int, store: str, strategies: Sequence[str], tmp: Path,
             meaning: bool = True) -> CaseResult:
    """Stage 2: stream the trace through one memory, reading every strategy each round."""
    from omniact_sdk.memory import HierarchicalMemory, InMemoryStore, SQLiteStore

    backend = SQLiteStore(tmp / f"{trace.case_id}.db") if store == "sqlite" else InMemoryStore()
    mem = HierarchicalMemory(backend, budget_tokens=budget, meaning=meaning)
    counter = mem.counter
    tokens: dict[str, list[int]] = {s: [] for s in strategies}
    retrieve: dict[str, list[float]] = {s: [] for s in strategies}
    update: list[float] = []
    embed: list[float] = []
    index: list[float] = []
    contexts: dict[str, str] = {}
    try:
        for rnd in trace.rounds:
            # The request is embedded once, as the planner shares it (timed apart).
            t0 = time.perf_counter()
            mem.embed(rnd.request)
            embed.append((time.perf_counter() - t0) * 1000)
            request_tokens = counter.count(rnd.request)
            # The loop reserves the current input's tokens; memory gets the rest of the budget.
            room = max(256, budget - request_tokens)
            for s in strategies:
                t0 = time.perf_counter()
                ctx = mem.context(rnd.request, strategy=s, budget_tokens=room)
                retrieve[s].append((time.perf_counter() - t0) * 1000)
                tokens[s].append(ctx.tokens + request_tokens)
                if rnd.kind == "downstream":
                    contexts[s] = ctx.text
            for event in rnd.events:
                t0 = time.perf_counter()
                mem.record(event)
                update.append((time.perf_counter() - t0) * 1000)
                # Events are seconds to minutes apart: the background index embeds what
                # was just stored in between (timed apart, off the critical path).
                t0 = time.perf_counter()
                mem.settle()
                index.append((time.perf_counter() - t0) * 1000)
    finally:
        mem.close()
    by_id = {c["id"]: c for c in trace.constraints}
    recalled, missed = {}, {}
    for s in strategies:
        miss = [cid for cid in trace.needs if not _present(contexts.get(s, ""), by_id[cid]["evidence"])]
        recalled[s] = len(trace.needs) - len(miss)
        missed[s] = miss
    # A revoked or replaced rule still in the context is a failure: a planner would act on it.
    shown = {s: [x["id"] for x in trace.stale if _present_any(contexts.get(s, ""), x["evidence"])]
             for s in strategies}
    return CaseResult(trace.case_id, trace.scenario, len(trace.rounds), trace.accumulated_tokens, tokens,
                      [r.kind for r in trace.rounds], recalled, len(trace.needs), update, retrieve, missed,
                      len(trace.stale), shown, embed, index)


def _median(xs: Sequence[float]) -> float:
    return round(statistics.median(xs), 4) if xs else 0.0


def _p95(xs: Sequence[float]) -> float:
    if not xs:
        return 0.0
    ys = sorted(xs)
    return round(ys[min(len(ys) - 1, int(0.95 * len(ys)))], 4)


def summarize(results: list[CaseResult], strategies: Sequence[str], budget: int) -> dict[str, Any]:
    raw_sum = sum(sum(r.tokens["raw"]) for r in results) if "raw" in strategies else 0
    all_updates = [x for r in results for x in r.update_ms]
    out: dict[str, Any] = {}
    for s in strategies:
        finals = [r.tokens[s][-1] for r in results]
        r50 = [r.tokens[s][min(49, len(r.tokens[s]) - 1)] for r in results]
        needed = sum(r.needed for r in results)
        by_scenario: dict[str, list[int]] = {}
        for r in results:
            got, need = by_scenario.setdefault(r.scenario, [0, 0])
            by_scenario[r.scenario] = [got + r.recalled[s], need + r.needed]
        retr = [x for r in results for x in r.retrieve_ms[s]]
        stale_total = sum(r.stale_total for r in results)
        out[s] = {
            "max_tokens": max(max(r.tokens[s]) for r in results),
            "final_tokens": round(statistics.mean(finals), 1),
            "final_tokens_max": max(finals),
            "round50_tokens": round(statistics.mean(r50), 1),
            "final_over_round50_max": round(max(f / max(1, a) for f, a in zip(finals, r50)), 3),
            "recall": round(sum(r.recalled[s] for r in results) / max(1, needed), 4),
            "recall_by_scenario": {k: round(g / max(1, n), 4) for k, (g, n) in by_scenario.items()},
            "compression": round(sum(sum(r.tokens[s]) for r in results) / raw_sum, 4) if raw_sum else None,
            "update_ms_median": _median(all_updates),
            "update_ms_p95": _p95(all_updates),
            "retrieve_ms_median": _median(retr),
            "retrieve_ms_p95": _p95(retr),
            "missed": {r.case_id: r.missed[s] for r in results if r.missed[s]},
            "stale_rules": stale_total,
            "stale_rate": round(sum(len(r.stale_shown[s]) for r in results) / stale_total, 4) if stale_total else None,
            "stale_shown": {r.case_id: r.stale_shown[s] for r in results if r.stale_shown[s]},
            "embed_ms_median": _median([x for r in results for x in r.embed_ms]),
            "index_ms_per_event_mean": round(statistics.mean([x for r in results for x in r.index_ms] or [0]), 3),
        }
    return out


def checks(summary: dict[str, Any], results: list[CaseResult], budget: int) -> dict[str, Any]:
    full, raw, sw = summary.get("full"), summary.get("raw"), summary.get("sliding_window")
    if not (full and raw and sw):
        return {}
    return {
        "full_max_within_budget": full["max_tokens"] <= budget,
        "raw_max_over_100k": raw["max_tokens"] > 100_000,
        "full_final_within_1.25x_round50": full["final_over_round50_max"] <= 1.25,
        "full_recall_at_least_0.95": full["recall"] >= 0.95,
        "sliding_window_recall_collapses": sw["recall"] <= 0.5 * full["recall"],
        "full_update_median_under_10ms": full["update_ms_median"] < 10,
        "full_retrieve_median_under_10ms": full["retrieve_ms_median"] < 10,
        "every_case_past_270_rounds": all(r.rounds > 270 for r in results),
        "every_case_past_100k_tokens": all(r.accumulated_tokens > 100_000 for r in results),
    }


def write_csv(path: Path, results: list[CaseResult], strategies: Sequence[str]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "scenario", "round", "kind", *strategies])
        for r in results:
            for i, kind in enumerate(r.kinds):
                w.writerow([r.case_id, r.scenario, i + 1, kind, *(r.tokens[s][i] for s in strategies)])


def plot(path: Path, results: list[CaseResult], strategies: Sequence[str], budget: int) -> Optional[str]:
    """Figure token_growth: mean per-call tokens per round, one panel per scenario."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return "matplotlib is not installed: no plot (pip install matplotlib)"
    scenarios = sorted({r.scenario for r in results})
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 4), squeeze=False, sharey=True)
    for ax, scenario in zip(axes[0], scenarios):
        rs = [r for r in results if r.scenario == scenario]
        n = min(len(r.tokens[strategies[0]]) for r in rs)  # rounds every case has: a true mean
        for s in strategies:
            ys = [statistics.mean(r.tokens[s][i] for r in rs) for i in range(n - 1)]
            ax.plot(range(1, n), ys, label=s, linewidth=1.4)
        ax.axhline(budget, color="grey", linestyle="--", linewidth=0.8)
        ax.set_yscale("log")
        ax.set_title(f"{scenario}: mean of {len(rs)} cases, first {n - 1} rounds")
        ax.set_xlabel("interaction round")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("per-call planner input tokens (log)")
    axes[0][-1].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return None


def load_cases(path: Optional[str]) -> dict[str, Any]:
    if path is None:
        from .memory_cases import default_cases

        return default_cases()
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise SystemExit(f"bench memory: cannot read case file {path}: {exc}")
    if not isinstance(data, dict) or not isinstance(data.get("cases"), list):
        raise SystemExit(f"bench memory: {path} has no 'cases' list (see docs/memory.md for the format)")
    for i, case in enumerate(data["cases"]):
        for key in ("id", "downstream"):
            if key not in case:
                raise SystemExit(f"bench memory: {path}: case {i} has no {key!r}")
        known = {c["id"] for c in case.get("constraints", [])}
        unknown = set(case["downstream"].get("needs", [])) - known
        if unknown:
            raise SystemExit(f"bench memory: {path}: case {case['id']} needs unknown constraints {sorted(unknown)}")
    return data


CASES_DIR = Path(__file__).resolve().parents[4] / "benchmarks" / "cases"
# Named case sets: the default set (generated), and the everyday-language set
# in two splits: ``natural-dev`` for tuning, ``natural-heldout`` never tuned on.
SETS = {"default": None, "natural-dev": "memory_natural_dev.json", "natural-dev-b": "memory_natural_dev_b.json",
        "natural-heldout": "memory_natural_heldout.json"}


def _set_data(name: str) -> dict[str, Any]:
    file = SETS[name]
    if file is None:
        return load_cases(None)
    path = CASES_DIR / file
    if not path.exists():
        raise SystemExit(f"bench memory: no case file {path} for set {name!r}")
    return load_cases(str(path))


def run_set(label: str, data: dict[str, Any], args: argparse.Namespace, argv: Optional[list[str]]) -> int:
    """Run one case set and write its report (``memory{_label}{_quick}.json`` and the plot)."""
    from omniact_sdk.memory import EstimatingTokenCounter

    settings = {**DEFAULTS, **(data.get("defaults") or {})}
    cases = data["cases"]
    if args.only:
        cases = [c for c in cases if c["id"] in set(args.only)]
    if args.quick:
        settings.update(QUICK)
        seen: set[str] = set()
        cases = [c for c in cases if not (c.get("scenario") in seen or seen.add(c.get("scenario")))]
    if not cases:
        print(f"bench memory: no cases to run in {label}", file=sys.stderr)
        return 2
    counter = EstimatingTokenCounter()
    strategies = list(STRATEGY_ORDER)
    results: list[CaseResult] = []
    t_start = time.perf_counter()
    print(f"[{label}] {len(cases)} cases, memory {'by meaning' if not args.words_only else 'by words only'}",
          flush=True)
    with tempfile.TemporaryDirectory(prefix="omniact-bench-memory-") as tmp:
        for k, case in enumerate(cases, 1):
            trace = build_trace(case, settings, counter)
            results.append(run_case(trace, budget=args.budget, store=args.store, strategies=strategies,
                                    tmp=Path(tmp), meaning=not args.words_only))
            r = results[-1]
            stale = f"  stale full {len(r.stale_shown['full'])}/{r.stale_total}" if r.stale_total else ""
            print(f"  [{k}/{len(cases)}] {r.case_id:<28} rounds {r.rounds:>4}  accumulated {r.accumulated_tokens:>7}  "
                  f"full max {max(r.tokens['full']):>5}  recall full {r.recalled['full']}/{r.needed} "
                  f"sliding {r.recalled['sliding_window']}/{r.needed}{stale}", flush=True)
    elapsed = time.perf_counter() - t_start
    summary = summarize(results, strategies, args.budget)
    result_checks = checks(summary, results, args.budget) if not args.quick else {}

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    suffix = ("" if label in ("default", "custom") else "_" + label.replace("-", "_")) + \
        ("_words" if args.words_only else "") + ("_quick" if args.quick else "")
    csv_path = out / f"memory_tokens{suffix}.csv"
    write_csv(csv_path, results, strategies)
    png_path = out / f"memory_token_growth{suffix}.png"
    note = plot(png_path, results, strategies, args.budget)
    command = "omniact bench memory " + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    report = {
        "command": command.strip(),
        "set": label,
        "split": data.get("split"),
        "memory": "words" if args.words_only else "meaning",
        "token_counter": counter.name,
        "budget_tokens": args.budget,
        "store": args.store,
        "settings": {k: v for k, v in settings.items() if k != "templates"},
        "cases": len(results),
        "rounds": {"min": min(r.rounds for r in results), "max": max(r.rounds for r in results)},
        "accumulated_tokens": {"min": min(r.accumulated_tokens for r in results),
                               "max": max(r.accumulated_tokens for r in results)},
        "elapsed_s": round(elapsed, 1),
        "strategies": summary,
        "checks": result_checks,
    }
    json_path = out / f"memory{suffix}.json"
    json_path.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")

    print(f"\nmemory benchmark [{label}]: {len(results)} cases, rounds {report['rounds']['min']}-"
          f"{report['rounds']['max']}, accumulated tokens {report['accumulated_tokens']['min']}-"
          f"{report['accumulated_tokens']['max']}, budget {args.budget}, {elapsed:.1f} s")
    head = f"{'strategy':<15}{'max':>9}{'final':>9}{'recall':>8}{'stale':>7}{'compr.':>8}{'upd ms':>8}{'ret ms':>8}"
    print(head)
    print("-" * len(head))
    for s in strategies:
        m = summary[s]
        stale = "-" if m["stale_rate"] is None else f"{m['stale_rate']:.2f}"
        print(f"{s:<15}{m['max_tokens']:>9}{m['final_tokens']:>9.0f}{m['recall']:>8.2f}{stale:>7}"
              f"{(m['compression'] or 0):>8.3f}{m['update_ms_median']:>8.2f}{m['retrieve_ms_median']:>8.2f}")
    print(f"request embedding (shared with the planner): median {summary['full']['embed_ms_median']:.2f} ms; "
          f"background indexing {summary['full']['index_ms_per_event_mean']:.2f} ms per event (mean)")
    for name, ok in result_checks.items():
        print(f"  [{'ok' if ok else 'FAIL'}] {name}")
    if note:
        print(f"note: {note}")
    print(f"wrote {json_path}, {csv_path}" + ("" if note else f", {png_path}"))
    return 0


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="omniact bench memory", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one case per scenario, short traces (CI smoke)")
    parser.add_argument("--cases", metavar="FILE", help="case file (JSON, format in docs/memory.md); overrides --set")
    parser.add_argument("--set", dest="sets", action="append", choices=(*SETS, "all"),
                        help="named case set(s) (default: default); natural-dev is for tuning, "
                             "natural-heldout is never tuned on; all runs the three")
    parser.add_argument("--words-only", action="store_true",
                        help="memory without meaning (cue words and shared words only), for comparison")
    parser.add_argument("--out", metavar="DIR", default="benchmarks/results", help="results folder")
    parser.add_argument("--budget", type=int, default=4000, help="token budget of the memory context")
    parser.add_argument("--store", choices=("sqlite", "memory"), default="sqlite", help="memory backend")
    parser.add_argument("--only", metavar="ID", action="append", help="run only these case ids")
    parser.add_argument("--write-cases", metavar="FILE", help="write the default case file and exit")
    parser.add_argument("--extraction", choices=("dev", "heldout", "all"),
                        help="score the durable-statement reader on the labelled utterances instead "
                             "(benchmarks/data/memory/extraction_*.json) and exit")
    parser.add_argument("--supersede", choices=("dev", "dev_b", "heldout", "all"),
                        help="which earlier rules a later sentence ends, one item at a time through the real "
                             "memory (benchmarks/data/memory/supersede_*.json; the reader is trained on dev; "
                             "heldout is never tuned on) and exit")
    parser.add_argument("--acting", choices=("dev", "heldout", "all"),
                        help="constraint satisfaction of the executed plans instead: the agent loop runs each "
                             "case's request with every strategy's context as its memory "
                             "(benchmarks/cases/memory_acting_*.json; heldout is never tuned on) and exit")
    args = parser.parse_args(argv)
    if args.acting:
        from .memory_acting import main as acting_main

        return acting_main(["dev", "heldout"] if args.acting == "all" else [args.acting], args, argv)
    if args.supersede:
        from .memory_supersede import main as supersede_main

        return supersede_main(["dev", "dev_b", "heldout"] if args.supersede == "all" else [args.supersede],
                              Path(args.out), words_only=args.words_only)
    if args.extraction:
        from .memory_extraction import main as extraction_main

        return extraction_main(["dev", "heldout"] if args.extraction == "all" else [args.extraction],
                               Path(args.out))

    if args.write_cases:
        from .memory_cases import default_cases

        Path(args.write_cases).write_text(json.dumps(default_cases(), indent=1) + "\n", encoding="utf-8")
        print(f"wrote {args.write_cases}")
        return 0
    if args.cases:
        return run_set("custom", load_cases(args.cases), args, argv)
    names = args.sets or ["default"]
    if "all" in names:
        names = list(SETS)
    rc = 0
    for name in dict.fromkeys(names):
        rc = max(rc, run_set(name, _set_data(name), args, argv))
    return rc


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
