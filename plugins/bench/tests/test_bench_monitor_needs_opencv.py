"""Without OpenCV the fast monitor cannot look at a frame: the monitor benchmark
says which extra is missing and exits non-zero, instead of scoring every trial
as a miss (F1 0.000, exit 0)."""

from __future__ import annotations

import sys

import pytest

pytestmark = pytest.mark.sim
pytest.importorskip("mujoco")


def test_monitor_benchmark_names_the_missing_opencv(monkeypatch, tmp_path, capsys):
    from omniact_bench.benchmarks.monitor import main

    monkeypatch.setitem(sys.modules, "cv2", None)  # import cv2 now raises ImportError
    assert main(["--quick", "--no-live", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "OpenCV" in err and "omniact-sdk[cv]" in err
    assert not list(tmp_path.iterdir())  # no results written
