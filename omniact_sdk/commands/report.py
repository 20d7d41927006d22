"""``omniact report RUN_DIR``: write a run's self-contained HTML page."""

from __future__ import annotations

import argparse

HELP = "write a run folder's report as one self-contained HTML page (frames, verdicts, memory plot)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written by 'omniact run' (holds run.json)")
    parser.add_argument("--out", metavar="FILE", default=None, help="where to write the page (default: RUN_DIR/report.html)")
    parser.add_argument("--open", action="store_true", help="open the page in the default web browser")


def run(args: argparse.Namespace) -> int:
    from ..report import write_report

    path = write_report(args.run_dir, args.out)
    print(f"report: {path}")
    if args.open:
        import webbrowser

        if not webbrowser.open(path.resolve().as_uri()):
            print("omniact report: no web browser found; open the file above yourself")
    return 0
