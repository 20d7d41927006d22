"""Real services on loopback for tests and benchmarks (Radicale, ...); nothing
here is imported by the tools themselves."""
