"""`omniact bench tasks --quick` runs in CI: the paper's six tasks, one perturbed
run each, every configuration, written in the documented shape, and with the
values it is meant to show: the closed loop achieves the paper's tasks (one
flaky run allowed: the embedded broker can drop a connection at start-up) and
beats plan-once execution. A run in which every task fails fails this test."""

from __future__ import annotations

import json

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_quick_task_benchmark_writes_results(tmp_path, capsys):
    from omniact_bench.benchmarks.tasks import main

    assert main(["--quick", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "tasks_quick.json").read_text())
    assert result["tasks"] == 6 and result["runs"] == 1
    assert set(result["configs"]) == {"full", "no_monitor", "open_loop"}
    for cfg in result["configs"].values():
        assert 0.0 <= cfg["e2e"] <= cfg["sub"] <= 1.0  # e2e needs every sub-task
        assert set(cfg["by_level"]) == {"L1", "L2", "L3"}
        assert set(cfg["by_platform"]) == {"manipulation", "navigation"}
        assert {"e2e", "sub"} <= set(cfg["by_level"]["L3"])
    full, blind = result["configs"]["full"], result["configs"]["open_loop"]
    # e2e is rounded to 4 places: 5 of 6 is 0.8333
    assert full["e2e"] >= 0.8, f"the full configuration achieved only {full['e2e']:.2f} of the paper's tasks"
    assert result["configs"]["no_monitor"]["e2e"] >= 0.65
    assert full["e2e"] > blind["e2e"] and full["sub"] > blind["sub"]
    rows = (tmp_path / "tasks_quick_runs.csv").read_text().splitlines()
    assert len(rows) == 1 + 18
    assert (tmp_path / "tasks_quick.png").stat().st_size > 10_000
    assert "crash" not in (tmp_path / "tasks_quick_runs.csv").read_text()
