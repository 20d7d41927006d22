"""Suite tasks with the learned pick_and_place next to the scripted expert.

Runs the default suite's cup tasks (three take the cup from the table onto the
tray, the move with the most suite tasks; one to the basket) through
``omniact_bench.tasks.TaskRunner`` in the chosen configurations, once per
executor: ``scripted`` (the embedded deployment's default) and
``lerobot:CHECKPOINT`` (``[settings.skills] pick_and_place = "lerobot"``).
Every run's calls are read back from its ``steps.jsonl``, so per run it also
counts, for the move's ``pick_and_place`` calls:

* ``claimed``: the skill said OK (before any monitor verdict);
* ``mismatch``: the skill said OK and the monitor's post-check said "not
  achieved" (the call becomes ``MISMATCH`` and the planner replans): caught;
* ``halted``: the monitor preempted the call while it ran (``PREEMPTED``);
* ``silent``: the run's last such call reached the planner as OK while the
  oracle says the cup is not where the task wants it (a silent failure nobody
  caught).

A checkpoint is trained for one instruction (the strategy refuses others), so
the tray tasks run with ``act_cup_tray_features`` and ``m-l3-plants-cup`` (cup
to the basket) with ``act_cup_basket_features``; ``--tasks`` picks them.

Each (executor, configuration) pair appends one JSON line per run to
``--rows``, so an interrupted sweep keeps what it measured; ``--summarise``
turns the rows into the result file.

    nice -n 10 .venv/bin/python benchmarks/lerobot_tasks.py --executor lerobot:act_cup_tray_features --config full \\
        --rows /tmp/rows.jsonl
    .venv/bin/python benchmarks/lerobot_tasks.py --summarise /tmp/rows.jsonl --out benchmarks/results/lerobot_tasks.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional

os.environ.setdefault("MUJOCO_GL", "egl")

#: The suite's cup tasks: three to the tray (the move with the most tasks), one to the basket.
TRAY_TASKS = ("m-l1-cup-to-tray", "m-l2-living-light-cup", "m-l3-shopping-dim-cup")
BASKET_TASKS = ("m-l3-plants-cup",)
ITEM = "cup"


def _calls(run_dir: str) -> list[dict[str, Any]]:
    """The move's pick_and_place outcomes of one run, in order."""
    out = []
    for line in (Path(run_dir) / "steps.jsonl").read_text().splitlines():
        for o in json.loads(line).get("outcomes") or []:
            call = o.get("call") or {}
            params = call.get("parameters") or {}
            if call.get("action") == "pick_and_place" and params.get("item_name") == ITEM:
                out.append(o["result"])
    return out


def _move_subtasks(task: Any) -> set[str]:
    """Names of the task's sub-tasks that check where the cup ends (the oracle's word on the move)."""
    return {s.name for s in task.subtasks if any(c.type == "object_at" and c.object == ITEM for c in s.check)}


def _row(rec: Any, executor: str, task: Any) -> dict[str, Any]:
    row = rec.as_dict()
    row["executor"] = executor
    names = _move_subtasks(task)
    move = [s for s in rec.score.subtasks if s.name in names]
    row["move_done"] = bool(move) and all(s.passed for s in move)  # the oracle: the cup is on the tray
    calls = _calls(rec.run_dir) if rec.run_dir else []
    codes = [c["code"] for c in calls]
    mismatch = sum(1 for c in calls if c["code"] == "MISMATCH")
    row.update(
        move_calls=len(calls), move_codes=codes,
        claimed=sum(1 for c in codes if c == "OK") + mismatch,
        mismatch=mismatch,
        halted=sum(1 for c in codes if c == "PREEMPTED"),
        silent=bool(codes) and codes[-1] == "OK" and not row["move_done"],
        messages=[c.get("message", "")[:160] for c in calls],
    )
    return row


def sweep(executor: str, configs: list[str], rows_path: Path, tasks: tuple[str, ...], runs_root: Path) -> None:
    from omniact_bench.benchmarks.tasks import executor_settings
    from omniact_bench.tasks.loader import load_suite
    from omniact_bench.tasks.runner import TaskRunner

    suite = load_suite()
    settings = executor_settings(executor)
    for cfg in configs:
        with TaskRunner(suite, config=cfg, runs_root=runs_root / executor.replace(":", "_") / cfg,
                        settings=settings) as runner:
            for tid in tasks:
                task = suite.task(tid)
                for index in range(len(task.runs)):
                    t0 = time.monotonic()
                    try:
                        row = _row(runner.run(task, index), executor, task)
                    except Exception as exc:  # one broken run must not lose the others
                        row = {"task_id": tid, "run": index, "config": cfg, "executor": executor, "e2e": False,
                               "perturbed": task.runs[index].perturbed,
                               "outcome": f"crash: {type(exc).__name__}: {exc}", "wall_s": time.monotonic() - t0}
                    with open(rows_path, "a") as fh:
                        fh.write(json.dumps(row, default=str) + "\n")
                    print(f"{executor:<32} {cfg:<10} {'ok  ' if row['e2e'] else 'FAIL'} {tid:<24} run {index} "
                          f"{row.get('move_codes')} silent={row.get('silent')} {row['wall_s']:.0f}s", flush=True)


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    groups: dict[str, dict[str, Any]] = {}
    for r in rows:
        groups.setdefault(r["executor"], {}).setdefault(r["config"], []).append(r)
        if r["executor"].startswith("lerobot:"):  # every learned checkpoint together: the learned executor
            groups.setdefault("lerobot", {}).setdefault(r["config"], []).append(r)
    out: dict[str, Any] = {}
    for ex, by_cfg in groups.items():
        out[ex] = {}
        for cfg, rs in by_cfg.items():
            n = len(rs)
            clean = [r for r in rs if not r["perturbed"]]
            pert = [r for r in rs if r["perturbed"]]
            out[ex][cfg] = {
                "runs": n,
                "e2e": round(sum(r["e2e"] for r in rs) / n, 3),
                "e2e_count": sum(r["e2e"] for r in rs),
                "move_done": sum(bool(r.get("move_done")) for r in rs),
                "clean_e2e": f"{sum(r['e2e'] for r in clean)}/{len(clean)}",
                "perturbed_e2e": f"{sum(r['e2e'] for r in pert)}/{len(pert)}",
                "move_calls": sum(r.get("move_calls", 0) for r in rs),
                "claimed_calls": sum(r.get("claimed", 0) for r in rs),
                "caught_by_post_check": sum(r.get("mismatch", 0) for r in rs),
                "halted_during_call": sum(r.get("halted", 0) for r in rs),
                "silent_failure_runs": sum(bool(r.get("silent")) for r in rs),
                "crashes": sum(str(r.get("outcome", "")).startswith("crash") for r in rs),
                "wall_s": round(sum(r.get("wall_s", 0) for r in rs), 1),
            }
        if "full" in out[ex] and "no_monitor" in out[ex]:
            out[ex]["full_minus_no_monitor"] = round(out[ex]["full"]["e2e"] - out[ex]["no_monitor"]["e2e"], 3)
    return out


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--executor", default="scripted", help="'scripted' or 'lerobot:CHECKPOINT'")
    p.add_argument("--config", default="full,no_monitor", help="comma-separated configurations")
    p.add_argument("--tasks", default=",".join(TRAY_TASKS + BASKET_TASKS))
    p.add_argument("--rows", type=Path, help="append one JSON line per run here")
    p.add_argument("--runs-root", type=Path, help="keep run folders here (default: a temporary folder)")
    p.add_argument("--summarise", type=Path, metavar="ROWS", help="summarise a rows file instead of running")
    p.add_argument("--out", type=Path, help="with --summarise: the result JSON")
    p.add_argument("--meta", type=Path, help="with --summarise: a JSON object merged into the result")
    args = p.parse_args(argv)
    if args.summarise:
        rows = [json.loads(line) for line in args.summarise.read_text().splitlines() if line.strip()]
        result = {**(json.loads(args.meta.read_text()) if args.meta else {}),
                  "summary": summarise(rows), "rows": rows}
        text = json.dumps(result, indent=1) + "\n"
        if args.out:
            args.out.write_text(text)
        print(json.dumps(result["summary"], indent=1))
        return 0
    if not args.rows:
        p.error("--rows is required when running")
    runs_root = args.runs_root or Path(tempfile.mkdtemp(prefix="omniact-lerobot-tasks-"))
    sweep(args.executor, [c.strip() for c in args.config.split(",")], args.rows,
          tuple(t.strip() for t in args.tasks.split(",")), runs_root)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
