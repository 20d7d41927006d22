"""SIGTERM (what systemd sends) and SIGINT (Ctrl-C) end a run as an emergency
stop does: the running call is stopped and reported, and the run's record is
complete (run.json finished, steps.jsonl with the stopped step, memory stored)."""

from __future__ import annotations

import json
import signal
import sqlite3
import time
from pathlib import Path

import pytest

from .conftest import omniact
from .test_calls import _deployment


def _wait_for(proc, text: str, timeout: float = 30.0) -> str:  # type: ignore[no-untyped-def]
    seen = ""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if not line:
            break
        seen += line
        if text in line:
            return seen
    raise AssertionError(f"{text!r} not seen in the output: {seen!r}")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_ends_the_run_like_an_emergency_stop(tmp_path: Path, probe_site: Path, sig: int) -> None:
    config = _deployment(tmp_path, [{"action": "hang_forever", "parameters": {"seconds": 120}},
                                    {"action": "speak", "parameters": {"message": "never said"}}], timeout=60)
    proc = omniact("run", "probe", "--no-monitor", "--config", str(config), "--runs-dir", str(tmp_path / "runs"),
                   site=probe_site)
    try:
        _wait_for(proc, "-> hang_forever")
        time.sleep(0.3)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 128 + sig, err
    [run] = list((tmp_path / "runs").iterdir())
    meta = json.loads((run / "run.json").read_text())
    assert meta["outcome"] == "estop" and meta["finished"]
    steps = [json.loads(line) for line in (run / "steps.jsonl").read_text().splitlines()]
    assert steps and steps[0]["outcomes"][0]["result"]["code"] == "CANCELLED"
    assert "never said" not in out
    with sqlite3.connect(tmp_path / "memory.db") as db:
        rows = [r[0] for r in db.execute("select payload from events")]
    assert any("hang_forever" in r and "CANCELLED" in r for r in rows), rows
