"""Planner benchmark.

Understanding (per split of ``benchmarks/data/planner``: ``dev`` for tuning,
``heldout`` never tuned on): exact-plan rate, wrong-action rate, ask rate and
latency per request of the intent planner on everyday requests, with the
names and skills of the started deployment (the embedded one by default), next
to the same planner limited to its sentence templates. Overheads: intent
matching per request, intent-planner cost per closed-loop step, and LLM-planner
cost per step excluding model time (against a loopback server whose answer is
instant; target <= 5 ms).

``omniact bench planner [--quick] [--split dev|dev_b|dev_c|heldout|all] [--config FILE] [--out DIR]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import statistics
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any, Optional

DATA = Path(__file__).resolve().parents[4] / "tests" / "planners" / "data" / "requests.json"
SPLITS = Path(__file__).resolve().parents[4] / "benchmarks" / "data" / "planner"
_FALLBACK = [
    "Pick up the pillbox from the tray and put it into the basket.",
    "Set the water heater's target temperature to 55°C.",
    "Check the simple steps for organizing the dishes, turn on the light to 80% brightness, put the bowls into "
    "the basket, and report the result.",
    "Go to the entrance area and check whether the umbrella is still there.",
    "Turn up the brightness of the living-room light, then go to the living room and check whether the remote "
    "control is on the sofa.",
    "Check whether it is going to rain today, turn on the entrance light, go to the entrance area and check "
    "whether the umbrella is still there, then report the result to me.",
]


def _requests() -> list[str]:
    if DATA.exists():
        return [c["request"] for c in json.loads(DATA.read_text("utf-8"))["cases"]]
    return list(_FALLBACK)


def _ms(values: list[float]) -> dict[str, float]:
    values = sorted(values)
    return {"median_ms": 1000 * statistics.median(values), "p95_ms": 1000 * values[int(0.95 * (len(values) - 1))],
            "max_ms": 1000 * values[-1], "n": len(values)}


def bench_matching(registry: Any, world: dict[str, list[str]], requests: list[str], repeats: int) -> dict[str, float]:
    from omniact_sdk.planners.intent import IntentPlanner

    planner = IntentPlanner(world=world)
    planner.parse(requests[0], registry)  # compile once, as a deployment does at start
    times = []
    for _ in range(repeats):
        for r in requests:
            t = time.perf_counter()
            planner.parse(r, registry)
            times.append(time.perf_counter() - t)
    return _ms(times)


def bench_intent_steps(registry: Any, world: dict[str, list[str]], requests: list[str],
                       repeats: int) -> dict[str, float]:
    """Per-step cost of the intent planner's loop after parsing (feedback absorb + next call + report)."""
    from omniact_sdk.actions import CallOutcome, SkillResult, StepFeedback
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.intent import IntentPlanner

    planner = IntentPlanner()
    times = []
    for _ in range(repeats):
        for r in requests:
            planner.reset()
            ctx = PlanningContext(request=r, registry=registry, world=world)
            planner.next_step(ctx)  # first step includes parsing (timed in matching)
            for n in range(2, 40):
                last = planner._awaiting  # noqa: SLF001 - benchmark of this very loop
                if last is None:
                    break
                step_calls = planner._plan.calls if planner._plan else []  # noqa: SLF001
                call = step_calls[min(last[1], len(step_calls) - 1)] if step_calls else None
                if call is not None:
                    ctx.history.append(StepFeedback(step_number=n - 1, outcomes=[
                        CallOutcome(call=call, result=SkillResult.success("", visible_objects=["umbrella"]))]))
                ctx.step_number = n
                t = time.perf_counter()
                step = planner.next_step(ctx)
                times.append(time.perf_counter() - t)
                if step.next_step is None:
                    break
    return _ms(times)


class _Instant(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    answer = b""

    def log_message(self, *args: object) -> None:
        pass

    def do_POST(self) -> None:
        self.rfile.read(int(self.headers.get("Content-Length") or 0))
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(self.answer)))
        self.end_headers()
        self.wfile.write(self.answer)


def bench_llm_steps(registry: Any, world: dict[str, list[str]], steps: int) -> dict[str, float]:
    """LLM planner per step minus the time inside the HTTP call (the model's time)."""
    from omniact_sdk.actions import CallOutcome, SkillCall, SkillResult, StepFeedback
    from omniact_sdk.models import OpenAIChatClient
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.llm import LLMPlanner

    step = {"current_step_analysis": {"visual_state": "", "task_progress": "", "next_action_reasoning": ""},
            "next_step": {"step_number": 1, "agent": "", "location": "", "action": "navigate_to",
                          "action_type": "act", "parameters": {"target_location": "entrance", "with_item": "none"}},
            "needs_human_input": False, "user_question": None}
    _Instant.answer = json.dumps({"choices": [{"message": {"content": json.dumps(step)}, "finish_reason": "stop"}],
                                  "usage": {"prompt_tokens": 1, "completion_tokens": 1}}).encode()
    server = ThreadingHTTPServer(("127.0.0.1", 0), _Instant)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        client = OpenAIChatClient(f"http://127.0.0.1:{server.server_address[1]}", response_format="json_object_schema")
        planner = LLMPlanner(client)
        call = SkillCall(action="navigate_to", parameters={"target_location": "entrance"})
        history = [StepFeedback(step_number=i, outcomes=[CallOutcome(call=call, result=SkillResult.success(
            "arrived", location="entrance"), state_update="the robot is at the entrance")]) for i in range(1, 9)]
        ctx = PlanningContext(request=_FALLBACK[5], registry=registry, world=world, history=history,
                              memory_context="User prefers short reports.\n" * 10)
        planner.next_step(ctx)
        overhead = []
        for _ in range(steps):
            t = time.perf_counter()
            planner.next_step(ctx)
            overhead.append(time.perf_counter() - t - planner.model_seconds)
        return _ms(overhead)
    finally:
        server.shutdown()
        server.server_close()


def deployment_names(config: str) -> tuple[Any, dict[str, list[str]]]:
    """Skills and world names of a started deployment: what ``omniact run`` plans with."""
    from omniact_sdk.config import load_deployment
    from omniact_sdk.runtime import Runtime

    runtime = Runtime(load_deployment(config)).start()
    try:
        return runtime.registry, runtime.world_names()
    finally:
        runtime.close()


def bench_understanding(registry: Any, world: dict[str, list[str]], splits: list[str], *,
                        limit: Optional[int] = None, progress: bool = True) -> dict[str, Any]:
    """Each split with the full planner and with templates only; per-case outcomes."""
    from omniact_sdk.planners.intent import IntentPlanner
    from .planner_eval import evaluate_planner, load_cases, summarize

    out: dict[str, Any] = {}
    for split in splits:
        path = SPLITS / f"{split}.json"
        if not path.exists():
            raise SystemExit(f"omniact bench planner: no case file {path}")
        cases = load_cases(path)[:limit]
        for variant, options in (("meaning", {}), ("templates", {"understanding": "templates"})):
            def tick(done: int, total: int) -> None:
                if not progress:
                    return
                tty = sys.stderr.isatty()
                if done == total or (tty and done % 10 == 0):  # a log gets one line per pass, a terminal a counter
                    print(f"{chr(13) if tty else ''}  {split:8} {variant:9} {done}/{total}",
                          end="\n" if done == total else "", file=sys.stderr, flush=True)

            results = evaluate_planner(lambda: IntentPlanner(world=world, **options), cases, registry, world,
                                       progress=tick)
            out[f"{split}/{variant}"] = {"summary": summarize(results),
                                         "cases": [r.__dict__ for r in results]}
    return out


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="omniact bench planner", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="small sizes for CI smoke")
    parser.add_argument("--out", default="benchmarks/results", help="folder for planner.json / planner.csv")
    parser.add_argument("--split", choices=("dev", "dev_b", "dev_c", "heldout", "all", "none"), default="all",
                        help="which everyday-request split(s) to score (default all: dev, dev_b, dev_c and "
                             "heldout; none: overheads only)")
    parser.add_argument("--config", default="embedded",
                        help="deployment whose started plugins give the skills and names (default embedded)")
    args = parser.parse_args(argv)
    # The latency target is for one core: keep BLAS to one thread unless the caller chose.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    understanding: dict[str, Any] = {}
    # Understanding and overheads both plan with what `omniact run` plans with: the deployment's skills and names.
    registry, world = deployment_names(args.config)
    if args.split != "none":
        splits = ["dev", "dev_b", "dev_c", "heldout"] if args.split == "all" else [args.split]
        understanding = bench_understanding(registry, world, splits, limit=40 if args.quick else None)
    requests = _requests()
    repeats = 1 if args.quick else 5
    rows = {
        "intent_match_per_request": bench_matching(registry, world, requests, repeats),
        "intent_planner_per_step": bench_intent_steps(registry, world, requests, repeats),
        "llm_planner_overhead_per_step": bench_llm_steps(registry, world, 20 if args.quick else 200),
    }
    if understanding:
        print(f"understanding ({args.config} deployment; targets on heldout: exact >= 0.90, wrong <= 0.01, "
              "median <= 50 ms)")
        print(f"{'split/planner':22} {'cases':>5} {'exact':>6} {'wrong':>6} {'ask':>6} {'refuse ok':>9} "
              f"{'median ms':>9} {'p95 ms':>7}")
        for key, block in understanding.items():
            s = block["summary"]
            print(f"{key:22} {s['cases']:5d} {s['exact_plan_rate']:6.3f} {s['wrong_action_rate']:6.3f} "
                  f"{s['ask_rate']:6.3f} {s['refusal_correct_rate']:9.3f} {s['median_ms']:9.1f} {s['p95_ms']:7.1f}")
    print(f"planner benchmark ({args.config} deployment's skills, {len(requests)} requests, "
          "target <= 5 ms per step)")
    print(f"{'measure':32} {'median ms':>10} {'p95 ms':>8} {'max ms':>8} {'n':>6}")
    for name, r in rows.items():
        print(f"{name:32} {r['median_ms']:10.2f} {r['p95_ms']:8.2f} {r['max_ms']:8.2f} {r['n']:6d}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "planner.json").write_text(json.dumps({"skills": f"deployment {args.config}", "quick": args.quick, "results": rows,
                                                  "understanding": {k: v["summary"] for k, v in
                                                                    understanding.items()}},
                                                 indent=2), encoding="utf-8")
    if understanding:
        with open(out / "planner_cases.csv", "w", encoding="utf-8", newline="") as f:
            import csv

            w = csv.writer(f)
            w.writerow(["split", "planner", "id", "expect", "outcome", "ms", "request", "calls", "question"])
            for key, block in understanding.items():
                split, variant = key.split("/")
                for c in block["cases"]:
                    w.writerow([split, variant, c["id"], c["expect"], c["outcome"], f"{1000 * c['seconds']:.1f}",
                                c["request"], json.dumps(c["calls"], ensure_ascii=False), c["question"] or ""])
    with open(out / "planner.csv", "w", encoding="utf-8") as f:
        f.write("measure,median_ms,p95_ms,max_ms,n\n")
        for name, r in rows.items():
            f.write(f"{name},{r['median_ms']:.3f},{r['p95_ms']:.3f},{r['max_ms']:.3f},{r['n']}\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
