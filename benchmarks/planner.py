"""Planner overhead and intent-matching time; see omniact_sdk/bench/planner.py."""

import sys

from omniact_sdk.bench.planner import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
