"""Prometheus metrics of ``omniact serve`` (``GET /metrics``), in a registry of
the service's own so that two services in one process (tests) do not clash."""

from __future__ import annotations

from typing import Any

from ..errors import require

__all__ = ["ServiceMetrics"]


class ServiceMetrics:
    def __init__(self) -> None:
        prom = require("prometheus_client", distribution="omniact-sdk", extra="serve")
        self._prom = prom
        r = self.registry = prom.CollectorRegistry()
        self.requests = prom.Counter("omniact_requests", "requests accepted", ["source"], registry=r)
        self.outcomes = prom.Counter("omniact_request_outcomes", "requests ended, by outcome", ["outcome"],
                                     registry=r)
        self.request_seconds = prom.Histogram("omniact_request_seconds", "request wall time (running)",
                                              buckets=(0.1, 0.5, 1, 2, 5, 10, 30, 60, 120, 300), registry=r)
        self.results = prom.Counter("omniact_skill_results", "skill calls by result code", ["skill", "code"],
                                    registry=r)
        self.monitor_checks = prom.Counter("omniact_monitor_checks", "post-action monitor checks by verdict",
                                           ["verdict"], registry=r)
        self.monitor_seconds = prom.Histogram("omniact_monitor_check_seconds", "post-action monitor check latency",
                                              buckets=(0.005, 0.01, 0.05, 0.1, 0.25, 0.5, 1, 2, 5), registry=r)
        self.preemptions = prom.Counter("omniact_preemptions", "physical calls halted by the monitor", registry=r)
        self.memory_tokens = prom.Histogram("omniact_memory_context_tokens", "memory context tokens per planner call",
                                            buckets=(0, 64, 256, 512, 1000, 2000, 4000, 8000), registry=r)
        self.queue = prom.Gauge("omniact_queue_length", "requests waiting", registry=r)
        self.estops = prom.Counter("omniact_estops", "emergency stops triggered", ["source"], registry=r)
        self.ready = prom.Gauge("omniact_ready", "1 when /readyz passes", registry=r)

    def step(self, record: dict[str, Any]) -> None:
        """Count one step record (as written to steps.jsonl)."""
        self.memory_tokens.observe(float(record.get("memory_tokens") or 0))
        for outcome in record.get("outcomes") or []:
            result = outcome.get("result") or {}
            code = str(result.get("code", ""))
            self.results.labels((outcome.get("call") or {}).get("action", "?"), code).inc()
            if code == "PREEMPTED":
                self.preemptions.inc()
            verification = (result.get("data") or {}).get("verification") or {}
            if verification:  # the executor's post-action check: achieved true / false / null (cannot tell)
                achieved = verification.get("achieved")
                self.monitor_checks.labels({True: "achieved", False: "not_achieved"}.get(achieved, "unsure")).inc()
                latency = verification.get("latency_ms")
                if isinstance(latency, (int, float)):
                    self.monitor_seconds.observe(float(latency) / 1000.0)

    def render(self) -> tuple[bytes, str]:
        return self._prom.generate_latest(self.registry), self._prom.CONTENT_TYPE_LATEST
