"""The monitor benchmark writes monitor.json with exactly the issue's keys."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim


def test_bench_smoke(tmp_path: Path) -> None:
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_bench.benchmarks.monitor import main

    assert main(["--quick", "--limit", "2", "--no-live", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "monitor_quick.json").read_text())
    assert set(data) == {"monitors", "preemption_ms_median", "preemption_ms_p95", "trials"}
    assert set(data["monitors"]["fast"]) == {"tp", "fn", "fp", "tn", "f1", "latency_ms_median", "latency_ms_p95"}
    assert data["trials"] == 2
    fast = data["monitors"]["fast"]
    # Trial 1 succeeds, trial 2 has its object removed: the pixel tier must tell them apart.
    assert (fast["tp"], fast["tn"], fast["fp"], fast["fn"]) == (1, 1, 0, 0) and fast["f1"] == 1.0
    assert (tmp_path / "monitor_quick_trials.csv").read_text().count("\n") == 3


def test_trial_files_are_data(tmp_path: Path) -> None:
    from omniact_bench.benchmarks.monitor_cases import load_trials, write_builtin

    paths = write_builtin(tmp_path)
    ext = load_trials(next(p for p in paths if p.name == "monitor_extended.json"))
    assert len(ext.trials) >= 200
    assert len({(t.item, t.target) for t in ext.trials}) > 5 and len({t.lighting for t in ext.trials}) > 10
    shipped = Path(__file__).parents[3] / "benchmarks" / "trials" / "monitor_balanced20.json"
    assert load_trials(shipped).model_dump() == load_trials(tmp_path / "monitor_balanced20.json").model_dump()
