"""Soak benchmark of ``omniact serve``: 500 requests in a row over HTTP to a
real service process, with its RSS and open file descriptors sampled as it
goes, against the same requests through ``Session.handle`` in this process.

    .venv/bin/python benchmarks/serve_soak.py [--requests 500] [--out benchmarks/results/serve_soak.json]

The deployment is the bare core with the offline web tools, SQLite memory in a
temporary folder and no monitor, and the request a cyber one ("What time is
it?"), so that the figure is the service's own overhead (HTTP, queue, worker,
event bus, run folders, retention), not the simulator's. Run-folder retention
is set to keep 50, so the disk stays bounded too.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
REQUEST = "What time is it?"
DEPLOYMENT = """name = "soak"
[monitor]
name = "none"
[memory]
backend = "sqlite"
options = {{ path = "{db}" }}
[settings.web_tools]
provider = "offline"
[settings.serve]
keep_runs = 50
"""


def _proc_stats(pid: int) -> dict[str, float]:
    status = Path(f"/proc/{pid}/status").read_text()
    rss_kb = int(re.search(r"VmRSS:\s+(\d+)", status).group(1))  # type: ignore[union-attr]
    return {"rss_mb": round(rss_kb / 1024, 1), "fds": len(os.listdir(f"/proc/{pid}/fd")),
            "threads": int(re.search(r"Threads:\s+(\d+)", status).group(1))}  # type: ignore[union-attr]


def _summary(latencies: list[float]) -> dict[str, float]:
    ms = sorted(x * 1000 for x in latencies)
    return {"median_ms": round(statistics.median(ms), 2), "mean_ms": round(statistics.fmean(ms), 2),
            "p95_ms": round(ms[int(len(ms) * 0.95) - 1], 2), "max_ms": round(ms[-1], 2)}


def in_process(config: Path, runs: Path, n: int) -> dict[str, Any]:
    from omniact_sdk.config import load_deployment
    from omniact_sdk.session import Session

    latencies, samples = [], []
    with Session(load_deployment(config), runs_root=runs) as session:
        session.handle(REQUEST)  # warm-up, as the service's first request below
        for i in range(n):
            t0 = time.perf_counter()
            result = session.handle(REQUEST)
            latencies.append(time.perf_counter() - t0)
            assert result.outcome == "done", result
            if i % 50 == 0 or i == n - 1:
                samples.append({"after": i + 1, "rss_mb": _proc_stats(os.getpid())["rss_mb"]})
    # Session.handle alone, for comparison: the part of the service's RSS growth that memory itself makes.
    return {"requests": n, **_summary(latencies), "rss_samples": samples,
            "rss_mb_growth_after_warmup": round(samples[-1]["rss_mb"] - samples[1]["rss_mb"], 1)}


def served(config: Path, runs: Path, n: int, sample_every: int) -> dict[str, Any]:
    from omniact_sdk.service.client import ServiceClient

    proc = subprocess.Popen([sys.executable, "-m", "omniact_sdk.cli", "serve", "--config", str(config), "--port", "0",
                             "--runs-dir", str(runs), "--log-format", "text"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, cwd=ROOT)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        url = re.search(r"console (http://\S+)/", line).group(1)  # type: ignore[union-attr]
        client = ServiceClient(url, timeout=120)
        client.call("POST", "/v1/requests?wait=120", {"text": REQUEST})  # warm-up
        samples, latencies, outcomes, runs_s = [], [], {}, []
        t_all = time.perf_counter()
        for i in range(n):
            t0 = time.perf_counter()
            status, body = client.call("POST", "/v1/requests?wait=120", {"text": REQUEST})
            latencies.append(time.perf_counter() - t0)
            assert status == 202, body
            runs_s.append(body["finished"] - body["started"])  # the agent loop inside the service
            outcomes[body["status"]] = outcomes.get(body["status"], 0) + 1
            if i % sample_every == 0 or i == n - 1:
                samples.append({"after": i + 1, **_proc_stats(proc.pid)})
        wall = time.perf_counter() - t_all
        kept = sum(1 for p in runs.iterdir() if (p / "run.json").exists())
        proc.terminate()
        rc = proc.wait(60)
    finally:
        if proc.poll() is None:
            proc.kill()
    first, last = samples[1] if len(samples) > 2 else samples[0], samples[-1]
    overhead = [rt - run for rt, run in zip(latencies, runs_s)]
    return {"requests": n, "wall_s": round(wall, 2), "outcomes": outcomes, **_summary(latencies),
            "agent_loop_in_service": _summary(runs_s), "round_trip_minus_agent_loop": _summary(overhead),
            "samples": samples, "rss_mb_growth_after_warmup": round(last["rss_mb"] - first["rss_mb"], 1),
            "fd_growth_after_warmup": last["fds"] - first["fds"], "run_folders_kept": kept, "exit_code": rc}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=500)
    parser.add_argument("--sample-every", type=int, default=50)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "serve_soak.json"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="omniact-soak-") as tmp:
        folder = Path(tmp)
        (folder / "a").mkdir()
        (folder / "b").mkdir()
        for part in ("a", "b"):
            (folder / part / "deployment.toml").write_text(DEPLOYMENT.format(db=folder / part / "memory.db"))
        direct = in_process(folder / "a" / "deployment.toml", folder / "a" / "runs", args.requests)
        service = served(folder / "b" / "deployment.toml", folder / "b" / "runs", args.requests, args.sample_every)
    result = {
        "benchmark": "serve_soak", "request": REQUEST, "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "python": platform.python_version(), "session_handle": direct, "service": service,
        "overhead_median_ms": round(service["median_ms"] - direct["median_ms"], 2),
        "service_own_overhead_median_ms": service["round_trip_minus_agent_loop"]["median_ms"],
        "note": "service latency is the POST /v1/requests?wait= round trip on loopback (HTTP, queue, worker, "
                "events, retention, run folder); session_handle is Session.handle in-process with the same "
                "deployment, run before the service on the same machine (2 cores shared with other work: "
                "the difference of medians carries that noise); service_own_overhead is each round trip minus "
                "the agent loop's own time inside the service (the request record's started..finished).",
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k != "service"}, indent=2))
    print(json.dumps({k: v for k, v in service.items() if k != "samples"}, indent=2))
    return 0 if service["exit_code"] == 0 and set(service["outcomes"]) == {"done"} else 1


if __name__ == "__main__":
    sys.exit(main())
