"""`omniact bench planner --quick` on the embedded deployment: every split is
scored with the deployment's own names, every case gets exactly one outcome, and
understanding by meaning plans more requests than the templates alone without
acting on a request that must not act."""

from __future__ import annotations

import csv
import json

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.slow]
pytest.importorskip("numpy")


def test_quick_planner_benchmark_scores_every_split(tmp_path):
    from omniact_bench.benchmarks.planner import main
    from omniact_bench.benchmarks.planner_eval import OUTCOMES

    assert main(["--quick", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "planner.json").read_text())
    u = result["understanding"]
    splits = ("dev", "dev_b", "dev_c", "heldout")
    assert set(u) == {f"{s}/{v}" for s in splits for v in ("meaning", "templates")}
    for split in splits:
        meaning, templates = u[f"{split}/meaning"], u[f"{split}/templates"]
        assert meaning["cases"] == templates["cases"] == 40
        assert sum(meaning["counts"].values()) == 40
        assert meaning["exact_plan_rate"] > templates["exact_plan_rate"]
    with open(tmp_path / "planner_cases.csv", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 40 * 2 * len(splits) and {r["outcome"] for r in rows} <= set(OUTCOMES)
    # A must-not-act case is never acted on by either planner in the quick slice.
    assert not [r for r in rows if r["expect"] == "ask" and r["outcome"] == "wrong"]
