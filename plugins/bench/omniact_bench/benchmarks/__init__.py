"""Benchmarks runnable as `omniact bench NAME` (one module per benchmark, each with main(argv))."""
