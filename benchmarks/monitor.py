"""Visual monitor benchmark: `python benchmarks/monitor.py [--quick]` (same as `omniact bench monitor`)."""
import sys

from omniact_bench.benchmarks.monitor import main

sys.exit(main())
