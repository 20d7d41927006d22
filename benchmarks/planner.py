"""Planner overhead and intent-matching time; see plugins/bench/omniact_bench/benchmarks/planner.py."""

import sys

from omniact_bench.benchmarks.planner import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
