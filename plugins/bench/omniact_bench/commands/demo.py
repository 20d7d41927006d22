"""``omniact demo``: the paper's six example requests on the embedded default."""

from __future__ import annotations

import argparse
import sys

HELP = "run the paper's example requests (one per level and platform) in simulation, with live progress"

# (task id in the default suite, run index): run 1 injects a failure where noted.
DEMO_RUNS = (
    ("m-l1-pillbox-to-basket", 1),  # the pillbox is pushed aside before the grasp: detected, re-observed, retried
    ("m-l2-water-heater", 1),  # the water heater ignores the first command: TIMEOUT, retried
    ("m-l3-dishes", 0),
    ("n-l1-umbrella", 0),
    ("n-l2-living-light-remote", 0),
    ("n-l3-rain-umbrella", 1),  # the umbrella has been taken away: the report must say so
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--runs-dir", metavar="DIR", help="where run folders go (default: $OMNIACT_RUNS_DIR or "
                                                          "~/.local/share/omniact/runs)")
    parser.add_argument("--only", metavar="TASK", action="append", help="run only these task ids (repeatable)")
    parser.add_argument("--no-monitor", action="store_true", help="without the visual monitor")
    parser.add_argument("--no-report", action="store_true", help="skip the HTML reports")
    parser.add_argument("--memory", metavar="DB", default=None,
                        help="SQLite memory file (default: ~/.local/share/omniact/memory.db); ':memory:' for none")


def run(args: argparse.Namespace) -> int:
    from omniact_sdk.report import write_report
    from ..tasks.loader import load_suite
    from ..tasks.runner import TaskRunner
    from omniact_sdk.live import LivePrinter

    suite = load_suite()
    runs = [(t, i) for t, i in DEMO_RUNS if not args.only or t in args.only]
    if not runs:
        print(f"no demo task matches {args.only}; choose from: {', '.join(t for t, _ in DEMO_RUNS)}", file=sys.stderr)
        return 2
    printer = LivePrinter()
    rows = []
    print(f"omniact demo: {len(runs)} requests on the embedded default "
          "(MuJoCo desk and home, simulated smart home, offline tools and planner)\n")
    memory = ({"backend": "memory"} if args.memory == ":memory:" else
              {"backend": "sqlite", "options": {"path": args.memory}} if args.memory else {"backend": "sqlite"})
    with TaskRunner(suite, config="no_monitor" if args.no_monitor else "full", runs_root=args.runs_dir,
                    on_event=printer, memory=memory) as runner:
        for task_id, index in runs:
            task = suite.task(task_id)
            note = task.runs[index].note if getattr(task.runs[index], "note", "") else ""
            print(f"[{task.platform} {task.level}] {task_id}" + (f"  (injected: {note})" if note else ""))
            record = runner.run(task, index)
            report = None
            if record.run_dir and not args.no_report:
                report = write_report(record.run_dir)
            verdict = "success" if record.score.e2e else f"not achieved ({record.score.sub:.0%} of sub-tasks)"
            print(f"   result: {verdict}; {record.wall_s:.1f} s" + (f"; report: {report}" if report else "") + "\n")
            rows.append((task_id, task.level, record.score.e2e, record.score.sub, str(report or record.run_dir)))
    print("summary")
    for task_id, level, e2e, sub, where in rows:
        print(f"  {'ok  ' if e2e else 'FAIL'}  {level}  {task_id:<28} sub-tasks {sub:4.0%}  {where}")
    done = sum(r[2] for r in rows)
    print(f"\n{done}/{len(rows)} requests achieved. Open a report in a browser to see the frames, "
          "monitor verdicts and memory use of each step.")
    return 0 if done == len(rows) else 1
