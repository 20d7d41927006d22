"""``omniact bench NAME [options]``: run a benchmark (a module in
:mod:`omniact_bench.benchmarks` with ``main(argv) -> int``); options go to it."""

from __future__ import annotations

import argparse
import importlib

HELP = "run a benchmark (omniact bench NAME --help for its options)"


def available() -> list[str]:
    from ..benchmarks import BENCHMARKS

    return sorted(BENCHMARKS)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    names = available()
    parser.epilog = "available benchmarks: " + (", ".join(names) or "none")
    parser.add_argument("name", nargs="?", metavar="NAME", help="which benchmark: " + ", ".join(names))
    parser.add_argument("options", nargs=argparse.REMAINDER, help="passed to the benchmark (e.g. --quick)")


def run(args: argparse.Namespace) -> int:
    names = available()
    if not args.name:
        print("available benchmarks: " + (", ".join(names) or "none"))
        return 2
    if args.name not in names:
        print(f"omniact bench: unknown benchmark {args.name!r}; available: {', '.join(names) or 'none'}")
        return 2
    module = importlib.import_module(f"omniact_bench.benchmarks.{args.name}")
    return int(module.main(list(args.options)) or 0)
