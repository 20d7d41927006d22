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


def test_wide_set_is_disjoint_and_wider() -> None:
    """The second evaluation set: its seeds are in none of the other sets nor in the training range, and its
    conditions reach beyond the extended set's (which tuning saw the like of)."""
    from omniact_bench.benchmarks.monitor_cases import SEED_RANGES, generate, generate_wide, load_trials

    shipped = Path(__file__).parents[3] / "benchmarks" / "trials"
    wide = load_trials(shipped / "monitor_wide.json")
    assert wide.model_dump() == generate_wide().model_dump()  # the file is what the generator writes
    ext = generate("extended", 240, seed=2, varied=True, preempt_every=2)
    others = {t.seed for name in ("monitor_extended", "monitor_balanced20", "monitor_quick")
              for t in load_trials(shipped / f"{name}.json").trials} | {t.seed for t in ext.trials}
    lo, hi = SEED_RANGES["wide"]
    tlo, thi = SEED_RANGES["train"]
    assert all(lo <= t.seed < hi for t in wide.trials)
    assert not {t.seed for t in wide.trials} & others
    assert thi <= lo or hi <= tlo
    assert {"bowl", "remote"} <= {t.item for t in wide.trials}
    assert all(t.layout() and ("remote", "remote", "table") in t.layout() for t in wide.trials if t.item == "remote")
    assert min(t.lighting for t in wide.trials) < min(t.lighting for t in ext.trials)
    assert max(t.lighting for t in wide.trials) > max(t.lighting for t in ext.trials)
    assert max(t.camera_noise for t in wide.trials) > max(t.camera_noise for t in ext.trials)
    slips = [t.perturbation["delay"] for t in wide.trials if (t.perturbation or {}).get("kind") == "slip_after_lift"]
    ext_slips = [t.perturbation["delay"] for t in ext.trials if (t.perturbation or {}).get("kind") == "slip_after_lift"]
    assert max(slips) > max(ext_slips) + 0.5
