"""The task suite per configuration: `python benchmarks/tasks.py [--quick]` (same as `omniact bench tasks`)."""
import sys

from omniact_bench.benchmarks.tasks import main

sys.exit(main())
