"""Startup cost of the SDK: `python benchmarks/runtime.py [--quick]` (same as `omniact bench runtime`)."""
import sys

from omniact_bench.benchmarks.runtime import main

sys.exit(main())
