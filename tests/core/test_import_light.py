"""Importing the SDK and discovering every installed plugin must not import any
heavy package: an appliance without torch, MuJoCo or OpenCV still starts, and
one with them starts fast. (Timings are in `omniact bench runtime`, not here.)"""

from __future__ import annotations

import json
import subprocess
import sys

from omniact_bench.benchmarks.runtime import HEAVY, DISCOVER_SCRIPT, IMPORT_SCRIPT


def _run(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_pulls_in_nothing_heavy():
    watched = HEAVY + ("pydantic", "pluggy")
    res = _run(f"import json, sys, omniact_sdk; print(json.dumps({{'heavy': [m for m in {watched!r} if m in sys.modules]}}))")
    assert res["heavy"] == [], "import omniact_sdk must stay lazy"
    res = _run(IMPORT_SCRIPT % (HEAVY,))
    assert res["heavy"] == [], "the skill and validation modules must not import heavy packages"


def test_discovering_all_bundled_plugins_pulls_in_nothing_heavy():
    res = _run(DISCOVER_SCRIPT % (HEAVY,))
    assert res["heavy"] == [], f"a plugin imports a heavy package at registration: {res['heavy']}"
    assert res["counts"]["skills"] >= 2
