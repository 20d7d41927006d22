"""Benchmarks runnable as `omniact bench NAME` (one module per benchmark, each with main(argv));
the other modules (cases, trials, the planner scorer) are what they use."""

#: The modules that ``omniact bench NAME`` runs.
BENCHMARKS = ("memory", "monitor", "monitor_stream", "planner", "runtime", "tasks")
