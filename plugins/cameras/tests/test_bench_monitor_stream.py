"""Smoke run of ``omniact bench monitor_stream`` (the numbers are the benchmark's, not this test's)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_two_trials_are_judged_on_both_paths(tmp_path: Path) -> None:
    pytest.importorskip("omniact_bench")
    from omniact_bench.benchmarks.monitor_stream import main

    assert main(["--quick", "--limit", "2", "--no-live", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "monitor_stream_quick.json").read_text())
    assert res["trials"] == 2 and set(res["monitors"]) == {"fast_direct", "fast_mjpeg"}
    assert res["frames_streamed"] > 0 and res["frames_out_of_step"] == 0
    assert res["pixel_mean_abs_diff"] < 15  # JPEG-close to the render, not another frame
