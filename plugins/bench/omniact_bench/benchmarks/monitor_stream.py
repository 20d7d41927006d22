"""The pixel tier on camera frames that crossed a real link (``omniact bench
monitor_stream``): each monitor-benchmark trial runs once in the MuJoCo
tabletop, and the fast monitor judges the same episode twice in one run, on
the direct sim frames and on the same frames streamed as HTTP MJPEG (one
loopback :class:`~omniact_cameras.mjpeg_server.MjpegServer` per camera, JPEG
encoded) and read back through the ``cameras.stream`` driver (PyAV). The F1
of both is reported side by side, with how far the streamed pixels are from
the rendered ones and the publish-to-read latency of the link. The trials
marked ``preempt`` also run live through the executor twice, watched through
the sim's cameras and through MJPEG streams of them (``--no-live`` skips it):
halts and preemption latency (perturbation onset to devices halted, sim time).

Writes ``monitor_stream.json`` (``--quick``: ``monitor_stream_quick.json``;
``--set balanced20``: ``monitor_stream_balanced20.json``) and a ``_trials.csv``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any, Optional

from .monitor import _pct, _r, _scores, _select

__all__ = ["main"]


class _Link:
    """One camera's loopback link: a publish-only MJPEG server and a stream driver reading it."""

    def __init__(self, name: str, width: int, height: int, quality: int, first: Any) -> None:
        from omniact_cameras.mjpeg_server import MjpegServer
        from omniact_cameras.stream import StreamCamera

        self.server = MjpegServer(quality=quality).start()
        # FFmpeg reads a few frames to open the stream: feed it until the driver is up.
        opening = threading.Event()

        def feed() -> None:
            while not opening.wait(0.05):
                self.server.publish(first)

        feeder = threading.Thread(target=feed, daemon=True)
        feeder.start()
        # Frames only come when published, so no timeout may call that a stall; equal frames are legit here.
        self.camera = StreamCamera({"url": self.server.url, "width": width, "height": height, "backend": "pyav",
                                    "freeze_after_s": 0, "stall_timeout_s": 600, "read_timeout_s": 10},
                                   name=name)
        try:
            self.camera.configure()
            self.camera.activate()
        finally:
            opening.set()
            feeder.join()
        time.sleep(0.3)  # what was in flight has arrived
        self.camera.read()  # from here on, one frame published is the next frame read
        self.previous: Any = None
        self.out_of_step = 0

    def send(self, frame: Any) -> tuple[Any, float]:
        """``frame`` through the link: the frame the driver reads, and the seconds it took."""
        import numpy as np

        from omniact_sdk.hal.camera import Frame

        t0 = time.perf_counter()
        self.server.publish(frame.image)
        got = self.camera.read()
        dt = time.perf_counter() - t0
        if self.previous is not None:  # the read frame must be the one just sent, not the one before
            to_sent = np.abs(got.image.astype(np.int16) - frame.image).mean()
            to_previous = np.abs(got.image.astype(np.int16) - self.previous).mean()
            self.out_of_step += int(to_previous + 0.05 < to_sent)  # equal frames in a row are not out of step
        self.previous = frame.image
        return Frame(image=got.image, timestamp=got.timestamp, camera=got.camera, seq=got.seq,
                     sim_time=frame.sim_time), dt

    def close(self) -> None:
        self.server.close()  # first: the end of the stream lets the driver's blocked read return
        self.camera.shutdown()


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="omniact bench monitor_stream", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="the 8-trial quick set")
    p.add_argument("--set", choices=["extended", "wide", "balanced20"], default="extended", help="built-in trial set")
    p.add_argument("--trials", help="a trial file (JSON, see omniact_bench/benchmarks/monitor_cases.py)")
    p.add_argument("--limit", type=int, default=0, help="run only the first N trials")
    p.add_argument("--quality", type=int, default=90, help="JPEG quality of the stream (IP cameras: 70-95)")
    p.add_argument("--rate", type=float, default=10.0, help="monitor rate of the live runs (Hz)")
    p.add_argument("--no-live", action="store_true", help="skip the live preemption runs")
    p.add_argument("--out", default="benchmarks/results", help="results folder")
    args = p.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        from . import sim_trials as sim
        from omniact_cameras.stream import StreamCamera  # noqa: F401
    except ImportError as exc:  # pragma: no cover - message for users without the plugins
        print(f"needs the MuJoCo and cameras plugins: pip install -e plugins/sim_mujoco -e 'plugins/cameras[stream]'"
              f" ({exc})")
        return 2
    import numpy as np

    from omniact_sdk.monitors.base import WatchTask
    from omniact_sdk.monitors.fast import FastMonitor

    ts, fname = _select(args)[0]
    fname = fname.replace("monitor", "monitor_stream", 1)
    trials = ts.trials[: args.limit] if args.limit else ts.trials
    print(f"monitor over MJPEG: {ts.name}, {len(trials)} trials, cameras {', '.join(ts.cameras)}, "
          f"JPEG quality {args.quality}", flush=True)
    rows: list[dict[str, Any]] = []
    links: dict[str, _Link] = {}
    latency: list[float] = []
    diffs: list[float] = []
    t_all = time.perf_counter()
    try:
        for i, trial in enumerate(trials):
            rec = sim.run_offline_trial(trial, ts.cameras, ts.width, ts.height)
            if not links:
                links = {c: _Link(c, ts.width, ts.height, args.quality, f.image) for c, f in rec["before"].items()}

            def stream(frames: dict[str, Any]) -> dict[str, Any]:
                out = {}
                for cam, frame in frames.items():
                    got, dt = links[cam].send(frame)
                    latency.append(dt * 1000)
                    diffs.append(float(np.abs(got.image.astype(np.int16) - frame.image.astype(np.int16)).mean()))
                    out[cam] = got
                return out

            streamed = {"before": stream(rec["before"]), "during": [stream(d) for d in rec["during"]],
                        "after": stream(rec["after"])}
            task = WatchTask("pick_and_place", {"item_name": trial.item, "source": trial.source, "target": trial.target})
            row: dict[str, Any] = {"id": trial.id, "item": trial.item, "source": trial.source, "target": trial.target,
                                   "perturbation": (trial.perturbation or {}).get("kind", ""),
                                   "camera_noise": trial.camera_noise, "lighting": trial.lighting,
                                   "label": rec["label"]}
            for name, frames in (("direct", rec), ("mjpeg", streamed)):
                mon = FastMonitor(rec["calibration"])
                ver = mon.verify(task, frames["before"], frames["during"], frames["after"])
                row[f"{name}_achieved"], row[f"{name}_ms"] = ver.achieved, ver.latency_s * 1000
            rows.append(row)
            same = "same" if row["direct_achieved"] is row["mjpeg_achieved"] else "DIFFERENT"
            print(f"  {i + 1:>3}/{len(trials)} {trial.id:>16} label={int(row['label'])} direct={row['direct_achieved']!s:<5}"
                  f" mjpeg={row['mjpeg_achieved']!s:<5} {same}", flush=True)
    finally:
        for link in links.values():
            link.close()
    live: dict[str, list[dict[str, Any]]] = {"direct": [], "mjpeg": []}
    if not args.no_live:
        for trial in [t for t in trials if t.preempt]:
            for path in live:
                servers: list[Any] = []
                res = sim.run_live_trial(trial, ts.cameras, ts.width, ts.height, args.rate,
                                         lambda cal: FastMonitor(cal),
                                         camera_devices=None if path == "direct" else _streamed(ts, servers))
                for srv in servers:
                    srv.close()
                res.update(id=trial.id, perturbation=(trial.perturbation or {}).get("kind", ""))
                live[path].append(res)
                print(f"  live {path:<6} {trial.id:>16} {res['perturbation'] or 'nominal':<16} {res['code']:<10} "
                      f"anomaly={res['anomaly']} latency={_r(res['preemption_ms'], 1)} ms", flush=True)
    result = {
        "trials": len(rows),
        "monitors": {"fast_direct": _scores(rows, "direct"), "fast_mjpeg": _scores(rows, "mjpeg")},
        "same_verdict": sum(1 for r in rows if r["direct_achieved"] is r["mjpeg_achieved"]),
        "jpeg_quality": args.quality,
        "frames_streamed": len(latency),
        "frames_out_of_step": sum(link.out_of_step for link in links.values()),
        "pixel_mean_abs_diff": _r(float(np.mean(diffs)), 3) if diffs else None,
        "link_ms_median": _r(_pct(latency, 0.5), 2), "link_ms_p95": _r(_pct(latency, 0.95), 2),
        "live": {path: _live_summary(runs) for path, runs in live.items()} if live["direct"] else None,
        "set": ts.name, "cameras": ts.cameras, "size": [ts.width, ts.height],
        "wall_s": round(time.perf_counter() - t_all, 1), "machine": f"{os.cpu_count()} cores",
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / fname).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    with open(out / f"{fname[:-5]}_trials.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else [])
        w.writeheader()
        for r in rows:
            w.writerow({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})
    print(f"\n{'frames':<14}{'TP':>4}{'FN':>4}{'FP':>4}{'TN':>4}{'F1':>8}")
    for name, s in result["monitors"].items():
        print(f"{name:<14}{s['tp']:>4}{s['fn']:>4}{s['fp']:>4}{s['tn']:>4}{s['f1']:>8.3f}")
    print(f"same verdict on {result['same_verdict']}/{len(rows)} trials; {len(latency)} frames streamed, pixels "
          f"{result['pixel_mean_abs_diff']} grey levels from the render on average; link median "
          f"{result['link_ms_median']} ms, p95 {result['link_ms_p95']} ms")
    if result["live"]:
        for path, summary in result["live"].items():
            print(f"live {path:<6}: {summary['preempted']}; false preemptions {summary['false_preemptions']}; "
                  f"preemption median {summary['preemption_ms_median']} ms, p95 {summary['preemption_ms_p95']} ms")
    print(f"wrote {out / fname}")
    return 0


def _streamed(ts: Any, servers: list[Any]) -> Any:
    """``camera_devices`` for a live run: each scene camera served as MJPEG at
    15 fps and read through ``cameras.stream``."""
    def make(world: Any) -> dict[str, Any]:
        from omniact_cameras.mjpeg_server import MjpegServer
        from omniact_cameras.stream import StreamCamera

        devices = {}
        for cam in ts.cameras:
            srv = MjpegServer(lambda cam=cam: world.render(cam, ts.width, ts.height), fps=15.0).start()
            servers.append(srv)
            # A render of a still scene repeats exactly, unlike a sensor: no frozen-image check here.
            dev = StreamCamera({"url": srv.url, "width": ts.width, "height": ts.height, "backend": "pyav",
                                "freeze_after_s": 0}, name=cam)
            dev.configure()
            dev.activate()
            devices[cam] = dev
        return devices

    return make


def _live_summary(runs: list[dict[str, Any]]) -> dict[str, Any]:
    perturbed = [r for r in runs if r["perturbation"]]
    nominal = [r for r in runs if not r["perturbation"]]
    lat = [r["preemption_ms"] for r in perturbed if r["preempted"] and r["preemption_ms"] is not None]
    early = [r for r in perturbed if r["preempted"] and r["preemption_ms"] is None]
    return {"runs": len(runs),
            "preempted": f"{len(lat)}/{len(perturbed)} perturbed live runs halted after the onset",
            "false_preemptions": f"{sum(r['preempted'] for r in nominal)}/{len(nominal)} nominal, "
                                 f"{len(early)}/{len(perturbed)} perturbed halted before the onset",
            "preemption_ms_median": _r(_pct(lat, 0.5), 1), "preemption_ms_p95": _r(_pct(lat, 0.95), 1),
            "codes": [r["code"] for r in runs]}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
