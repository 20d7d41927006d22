"""Runtime benchmark: how fast the SDK starts on a small appliance.

Measures, each in fresh interpreter processes (median of ``--runs``):
- ``import omniact_sdk`` in-process time, and with the skill/validation
  modules (which pull in pydantic), as a user's first real import would;
- discovery of every installed plugin (entry points loaded, all registration
  hooks called: skills, drivers, monitors, memory backends, planners, model
  clients), in-process time;
- which heavy modules the import and the discovery pulled in (must be none).

Writes ``runtime.json`` under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional, Sequence

HEAVY = ("torch", "lerobot", "mujoco", "cv2", "ur_rtde", "rtde_control", "rtde_receive", "paho", "numpy",
         "amqtt", "sentence_transformers", "pocketsphinx", "llama_cpp", "av", "pyrealsense2")

DISCOVER_SCRIPT = r"""
import json, sys, time
t0 = time.perf_counter()
from omniact_sdk.plugins import PluginHost
host = PluginHost()
registry = host.skills()
counts = {"skills": len(registry)}
for kind in ("drivers", "monitors", "memory_backends", "planners", "model_clients"):
    counts[kind] = len(getattr(host, kind)())
elapsed = time.perf_counter() - t0
records = host.records()
heavy = sorted(m for m in %r if m in sys.modules)
print(json.dumps({"seconds": elapsed, "counts": counts, "heavy": heavy,
                  "plugins": len(records), "failed": [r.name for r in records if r.status == "failed"]}))
"""

IMPORT_SCRIPT = r"""
import json, sys, time
t0 = time.perf_counter()
import omniact_sdk
t1 = time.perf_counter()
import omniact_sdk.skills, omniact_sdk.validation
t2 = time.perf_counter()
heavy = sorted(m for m in %r if m in sys.modules)
print(json.dumps({"import": t1 - t0, "with_skills": t2 - t0, "heavy": heavy}))
"""


def _wall(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return time.perf_counter() - t0, out


def measure(runs: int) -> dict:
    py = sys.executable
    base, imp, imp_skills, disc = [], [], [], []
    heavy_import: set[str] = set()
    last: dict = {}
    for _ in range(runs):
        base.append(_wall([py, "-c", "pass"])[0])
        _, out = _wall([py, "-c", IMPORT_SCRIPT % (HEAVY,)])
        got = json.loads(out)
        imp.append(got["import"])
        imp_skills.append(got["with_skills"])
        heavy_import |= set(got["heavy"])
        _, out = _wall([py, "-c", DISCOVER_SCRIPT % (HEAVY,)])
        last = json.loads(out.strip().splitlines()[-1])
        disc.append(last["seconds"])
    return {
        "runs": runs,
        "python_start_ms_median": 1000 * statistics.median(base),
        "import_ms_median": 1000 * statistics.median(imp),
        "import_with_skills_ms_median": 1000 * statistics.median(imp_skills),
        "import_heavy_modules": sorted(heavy_import),
        "discovery_ms_median": 1000 * statistics.median(disc),
        "discovery_ms_p95": 1000 * sorted(disc)[max(0, int(round(0.95 * len(disc))) - 1)],
        "discovery_counts": last.get("counts", {}),
        "discovery_heavy_modules": last.get("heavy", []),
        "plugins": last.get("plugins", 0),
        "failed_plugins": last.get("failed", []),
    }


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="omniact bench runtime", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=15, help="fresh processes per measurement (default 15)")
    parser.add_argument("--quick", action="store_true", help="5 runs")
    parser.add_argument("--out", default="benchmarks/results", help="folder for runtime.json")
    args = parser.parse_args(argv)
    runs = 5 if args.quick else max(1, args.runs)
    res = measure(runs)
    rows = [
        ("python start (ms, median)", f"{res['python_start_ms_median']:.1f}", ""),
        ("import omniact_sdk (ms, median)", f"{res['import_ms_median']:.1f}", "< 150"),
        ("import omniact_sdk + skills/validation/pydantic (ms)", f"{res['import_with_skills_ms_median']:.1f}", "< 150"),
        ("discover all plugins (ms, median)", f"{res['discovery_ms_median']:.1f}", "< 300"),
        ("discover all plugins (ms, p95)", f"{res['discovery_ms_p95']:.1f}", ""),
        ("heavy modules after import", ", ".join(res["import_heavy_modules"]) or "none", "none"),
        ("heavy modules after discovery", ", ".join(res["discovery_heavy_modules"]) or "none", "none"),
        ("plugins / failed", f"{res['plugins']} / {len(res['failed_plugins'])}", ""),
        ("registered", ", ".join(f"{v} {k}" for k, v in res["discovery_counts"].items()), ""),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"runtime benchmark ({runs} runs each, {sys.executable})")
    for name, value, target in rows:
        print(f"  {name:<{width}}  {value:<12} {('target ' + target) if target else ''}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "runtime.json").write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {out / 'runtime.json'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
