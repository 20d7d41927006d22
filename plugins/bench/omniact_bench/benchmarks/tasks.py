"""``omniact bench tasks``: the task suite in simulation, per configuration.

For every task and run of the suite (3 runs per task in the default suite: run 0
clean, runs 1-2 with varied seeds, initial conditions and injected failures),
for each configuration:

- ``full``: visual monitor + reflective memory + step-wise replanning (OmniAct);
- ``no_monitor``: step-wise planning without visual preemption (SayCan-like);
- ``open_loop``: plan once, execute blind (Code-as-Policies-like).

All share the offline intent planner and the same skills. Scores come from the
simulator's oracle, the device states and the recorded calls (see
docs/tasks.md). These are simulation numbers with a scripted expert and an
offline planner, not the paper's real-world setting.

Writes ``tasks.json`` (per configuration under ``configs``: ``e2e``, ``sub``,
``by_level``, ``by_platform``, ``perturbed``), ``tasks_runs.csv`` (one row per
run) and ``tasks.png`` (bar chart) under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional, Sequence

QUICK_TASKS = ("m-l1-pillbox-to-basket", "m-l2-water-heater", "m-l3-dishes",
               "n-l1-umbrella", "n-l2-living-light-remote", "n-l3-rain-umbrella")


def _mean(values: Sequence[float]) -> float:
    return round(statistics.fmean(values), 4) if values else 0.0


def _group(rows: list[dict[str, Any]]) -> dict[str, float]:
    return {"e2e": _mean([float(r["e2e"]) for r in rows]), "sub": _mean([float(r["sub"]) for r in rows]),
            "n": len(rows)}


def summarise(rows: list[dict[str, Any]], configs: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for cfg in configs:
        mine = [r for r in rows if r["config"] == cfg]
        entry = _group(mine)
        entry["by_level"] = {lvl: _group([r for r in mine if r["level"] == lvl]) for lvl in ("L1", "L2", "L3")}
        entry["by_platform"] = {p: _group([r for r in mine if r["platform"] == p])
                                for p in ("manipulation", "navigation")}
        entry["perturbed"] = _group([r for r in mine if r["perturbed"]])
        entry["clean"] = _group([r for r in mine if not r["perturbed"]])
        out[cfg] = entry
    return out


def plot(summary: dict[str, Any], path: Path) -> Optional[Path]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install 'omniact-sdk[bench]')")
        return None
    groups = ["L1", "L2", "L3", "all", "perturbed"]
    configs = list(summary)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    width = 0.8 / max(1, len(configs))
    for ax, metric, title in ((axes[0], "sub", "sub-task success"), (axes[1], "e2e", "end-to-end success")):
        for i, cfg in enumerate(configs):
            s = summary[cfg]
            vals = [s["by_level"][g][metric] for g in groups[:3]] + [s[metric], s["perturbed"][metric]]
            xs = [j + (i - (len(configs) - 1) / 2) * width for j in range(len(groups))]
            bars = ax.bar(xs, [100 * v for v in vals], width, label=cfg.replace("_", "-"))
            for b, v in zip(bars, vals):
                ax.text(b.get_x() + b.get_width() / 2, 100 * v + 1, f"{100 * v:.0f}", ha="center", fontsize=7)
        ax.set_xticks(range(len(groups)), groups)
        ax.set_title(title)
        ax.set_ylim(0, 110)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("% of runs")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(configs), fontsize=9, frameon=False)
    fig.suptitle("Task suite in simulation (offline intent planner, scripted expert)")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def executor_settings(executor: str) -> dict[str, dict[str, Any]]:
    """The [settings.*] sections that select who runs ``pick_and_place``."""
    if executor == "scripted":
        return {}
    kind, _, checkpoint = executor.partition(":")
    if kind != "lerobot" or not checkpoint:
        raise ValueError(f"unknown executor {executor!r}; use 'scripted' or 'lerobot:CHECKPOINT'")
    return {"skills": {"pick_and_place": "lerobot"}, "lerobot": {"checkpoint": checkpoint}}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="omniact bench tasks", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--suite", metavar="FILE", help="a suite file (default: the shipped 40-task suite)")
    parser.add_argument("--configs", default="full,no_monitor,open_loop", help="comma-separated configurations")
    parser.add_argument("--tasks", metavar="IDS", help="comma-separated task ids (default: all)")
    parser.add_argument("--runs", metavar="LIST", help="comma-separated run indices (default: every run of a task)")
    parser.add_argument("--quick", action="store_true",
                        help="CI size: the paper's six example tasks, their first perturbed run only")
    parser.add_argument("--executor", default="scripted", metavar="NAME",
                        help="who runs pick_and_place: 'scripted' (the deployment's default) or "
                             "'lerobot:CHECKPOINT' (the learned policy, [settings.lerobot] checkpoint)")
    parser.add_argument("--out", default="benchmarks/results", help="folder for tasks.json/csv/png")
    parser.add_argument("--keep-runs", metavar="DIR", help="keep every run folder under DIR (default: deleted)")
    args = parser.parse_args(argv)

    from ..tasks.loader import load_suite
    from ..tasks.runner import CONFIGS, TaskRunner

    configs = [c.strip() for c in args.configs.split(",") if c.strip()]
    bad = [c for c in configs if c not in CONFIGS]
    if bad:
        parser.error(f"unknown configuration(s) {bad}; choose from {', '.join(CONFIGS)}")
    try:
        settings = executor_settings(args.executor)
    except ValueError as exc:
        parser.error(str(exc))
    suite = load_suite(args.suite)
    tasks = suite.tasks
    if args.tasks or args.quick:
        wanted = [t.strip() for t in args.tasks.split(",")] if args.tasks else list(QUICK_TASKS)
        tasks = [suite.task(t) for t in wanted]
    plan: list[tuple[Any, int]] = []
    for task in tasks:
        if args.runs:
            indices = [int(i) for i in args.runs.split(",")]
        elif args.quick:
            indices = [next((i for i, r in enumerate(task.runs) if r.perturbed), 0)]
        else:
            indices = list(range(len(task.runs)))
        plan += [(task, i) for i in indices if i < len(task.runs)]

    runs_root = Path(args.keep_runs) if args.keep_runs else Path(tempfile.mkdtemp(prefix="omniact-bench-tasks-"))
    rows: list[dict[str, Any]] = []
    t_start = time.monotonic()
    total = len(plan) * len(configs)
    done = 0
    try:
        for cfg in configs:
            with TaskRunner(suite, config=cfg, runs_root=runs_root / cfg, settings=settings) as runner:
                for task, index in plan:
                    try:
                        rec = runner.run(task, index)
                        row = rec.as_dict()
                    except Exception as exc:  # one broken run must not lose the others
                        row = {"task_id": task.id, "platform": task.platform, "level": task.level, "run": index,
                               "perturbed": task.runs[index].perturbed, "config": cfg, "e2e": False, "sub": 0.0,
                               "outcome": f"crash: {type(exc).__name__}: {exc}", "run_dir": None,
                               "wall_s": 0.0, "final_report": None}
                    rows.append(row)
                    done += 1
                    mark = "ok  " if row["e2e"] else "FAIL"
                    print(f"[{done:>3}/{total}] {cfg:<10} {mark} {row['task_id']:<30} run {index} "
                          f"sub {row['sub']:.2f}  {row['wall_s']:.1f}s  {row['outcome']}", flush=True)
    finally:
        if not args.keep_runs:
            shutil.rmtree(runs_root, ignore_errors=True)

    summary = summarise(rows, configs)
    result = {
        "suite": suite.name, "tasks": len(tasks), "runs": round(len(plan) / max(1, len(tasks)), 2),
        "runs_per_config": len(plan), "runs_total": len(rows), "quick": args.quick,
        "wall_s": round(time.monotonic() - t_start, 1), "executor": args.executor,
        "command": "omniact bench tasks " + " ".join(argv if argv is not None else sys.argv[1:]),
        "note": "simulation with a scripted expert and the offline intent planner, not the paper's real-world setting",
        "configs": summary,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "tasks_quick" if args.quick else "tasks"
    (out / f"{stem}.json").write_text(json.dumps(result, indent=2) + "\n")
    with open(out / f"{stem}_runs.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["task_id"])
        writer.writeheader()
        writer.writerows(rows)
    png = plot(summary, out / f"{stem}.png")

    print(f"\n{len(tasks)} tasks x {len(plan) // max(1, len(tasks))} runs, {result['wall_s']} s")
    header = f"{'config':<11} {'e2e':>6} {'sub':>6} | {'L1 e2e':>6} {'L2 e2e':>6} {'L3 e2e':>6} | " \
             f"{'manip':>6} {'nav':>6} | {'pert.':>6}"
    print(header)
    print("-" * len(header))
    for cfg, s in summary.items():
        lv, pf = s["by_level"], s["by_platform"]
        print(f"{cfg:<11} {s['e2e']:>6.2f} {s['sub']:>6.2f} | {lv['L1']['e2e']:>6.2f} {lv['L2']['e2e']:>6.2f} "
              f"{lv['L3']['e2e']:>6.2f} | {pf['manipulation']['e2e']:>6.2f} {pf['navigation']['e2e']:>6.2f} | "
              f"{s['perturbed']['e2e']:>6.2f}")
    print(f"wrote {out / (stem + '.json')}, {out / (stem + '_runs.csv')}" + (f", {png}" if png else ""))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
