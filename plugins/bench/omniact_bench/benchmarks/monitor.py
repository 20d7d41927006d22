"""Monitor benchmark (``omniact bench monitor``): verification accuracy and
latency per monitor, and preemption latency, on sim pick-and-place trials.

Each trial is run in the MuJoCo tabletop (as fast as it goes) with frames
captured before, during and after; the evaluation oracle labels it (positive =
the object ends in the target, the paper's "expected post-action state
achieved"); every monitor then judges the same frames without the oracle.
Trials marked ``preempt`` are also run live through the executor in real
time with the open-loop skill and the fast monitor at ``--rate`` Hz, the
cameras' depth streams included (so the fast tier watches with its depth
watch; ``--no-depth``: the hue watch); the preemption latency is the
perturbation's onset to the devices halted, both in sim time, and each live
run says where it went (onset to the frame that showed it, frame to verdict,
verdict to halt). ``--live-only`` reruns only the live runs and writes their
keys over a set's existing results.

Monitors: ``fast`` (pixels), ``depth`` (3-D change from the fixed cameras'
depth, rendered with the colour), ``learned`` (the CNN, when torch and the
checkpoint are there), ``cascade`` (depth, fast, learned by cost; the VLM per
``--confirm`` with ``--vlm-url``), ``vlm`` alone with ``--vlm-url``.

By default both evaluation sets run, ``extended`` and ``wide``. Writes under
``--out``, per set: ``monitor.json`` (extended; ``monitor_wide.json``,
``monitor_quick.json``, ``monitor_balanced20.json``) with the issue's keys,
``<same>_details.json`` (per perturbation kind and object class, cascade tier
shares, live runs) and ``<same>_trials.csv``; with several sets also
``monitor_sets.json``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

__all__ = ["main"]


def _pct(values: Sequence[float], q: float) -> Optional[float]:
    if not values:
        return None
    vs = sorted(values)
    k = (len(vs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(vs) - 1)
    return vs[lo] + (vs[hi] - vs[lo]) * (k - lo)


def _r(v: Optional[float], nd: int = 2) -> Optional[float]:
    return None if v is None else round(v, nd)


def _scores(rows: list[dict[str, Any]], name: str) -> dict[str, Any]:
    tp = sum(1 for r in rows if r["label"] and r[f"{name}_achieved"] is True)
    fn = sum(1 for r in rows if r["label"] and r[f"{name}_achieved"] is not True)
    fp = sum(1 for r in rows if not r["label"] and r[f"{name}_achieved"] is True)
    tn = sum(1 for r in rows if not r["label"] and r[f"{name}_achieved"] is not True)
    f1 = 2 * tp / (2 * tp + fp + fn) if tp else 0.0
    lat = [r[f"{name}_ms"] for r in rows if r.get(f"{name}_ms") is not None]
    return {"tp": tp, "fn": fn, "fp": fp, "tn": tn, "f1": round(f1, 4),
            "latency_ms_median": _r(_pct(lat, 0.5), 3), "latency_ms_p95": _r(_pct(lat, 0.95), 3)}


def _monitors(args: argparse.Namespace) -> tuple[dict[str, Callable[[Any], Any]], list[str]]:
    """Monitor factories by name (each takes the trial's calibration), and what was left out and why."""
    from omniact_sdk.monitors.base import MonitorError
    from omniact_sdk.monitors.cascade import CascadeMonitor
    from omniact_sdk.monitors.depth import DepthMonitor
    from omniact_sdk.monitors.fast import FastMonitor
    from omniact_sdk.monitors.vlm import VLMMonitor

    out: dict[str, Callable[[Any], Any]] = {"fast": lambda cal: FastMonitor(cal), "depth": lambda cal: DepthMonitor(cal)}
    skipped: list[str] = []
    learned: Optional[Callable[[Any], Any]] = None
    if not args.no_learned:
        try:
            from omniact_sdk.monitors.learned import LearnedMonitor, load_model

            net = load_model(args.checkpoint or None)  # once: every trial's monitor shares the weights

            def learned(cal: Any) -> Any:
                return LearnedMonitor(cal, net=net)

            out["learned"] = learned
        except MonitorError as exc:
            skipped.append(f"learned: {exc}")
    vlm: Optional[Callable[[Any], Any]] = None
    if args.vlm_url:
        def vlm(cal: Any) -> Any:
            return VLMMonitor(base_url=args.vlm_url, model=args.vlm_model, timeout=args.vlm_timeout)

        out["vlm"] = vlm
    out["cascade"] = lambda cal: CascadeMonitor(FastMonitor(cal), vlm(cal) if vlm else None, confirm=args.confirm,
                                                depth=DepthMonitor(cal), learned=learned(cal) if learned else None)
    return out, skipped


SETS = {"balanced20": (20, 1, False, 1), "extended": (240, 2, True, 2), "quick": (8, 3, True, 1)}


def _select(args: argparse.Namespace) -> list[tuple[Any, str]]:
    from .monitor_cases import generate, generate_wide, load_trials

    if args.trials:
        ts = load_trials(args.trials)
        return [(ts, f"monitor_{Path(args.trials).stem}.json")]
    out = []
    for name in (["quick"] if args.quick else [n.strip() for n in args.set.split(",") if n.strip()]):
        if name == "wide":
            out.append((generate_wide(), "monitor_wide.json"))
            continue
        if name not in SETS:
            raise SystemExit(f"unknown trial set {name!r}; built-in: {', '.join([*SETS, 'wide'])}")
        n, seed, varied, every = SETS[name]
        out.append((generate(name, n, seed=seed, varied=varied, preempt_every=every),
                    "monitor.json" if name == "extended" else f"monitor_{name}.json"))
    return out


def _by(rows: list[dict[str, Any]], names: Sequence[str], key: str) -> dict[str, Any]:
    """F1 (where positives exist) and accuracy of every monitor per value of ``key``."""
    out: dict[str, Any] = {}
    for k in sorted({r[key] or "nominal" for r in rows}):
        sub = [r for r in rows if (r[key] or "nominal") == k]
        out[k] = {"n": len(sub), "positives": sum(r["label"] for r in sub),
                  **{m: {"f1": _scores(sub, m)["f1"] if any(r["label"] for r in sub) else None,
                         "correct": sum(1 for r in sub if r.get(f"{m}_achieved") is r["label"])} for m in names}}
    return out


def _run_set(args: argparse.Namespace, ts: Any, fname: str, monitors: dict[str, Callable[[Any], Any]],
             skipped: list[str]) -> dict[str, Any]:
    from omniact_sdk.monitors.base import WatchTask

    from . import sim_trials as sim

    trials = ts.trials[: args.limit] if args.limit else ts.trials
    fixed = [c for c in ts.cameras if c != "wrist"]
    depth = () if args.no_depth else tuple(fixed)
    rows: list[dict[str, Any]] = []
    t_all = time.perf_counter()
    print(f"monitor benchmark: {ts.name}, {len(trials)} trials, monitors: {', '.join(monitors)}", flush=True)
    for i, trial in enumerate([] if args.live_only else trials):
        rec = sim.run_offline_trial(trial, ts.cameras, ts.width, ts.height, depth=depth)
        task = WatchTask("pick_and_place", {"item_name": trial.item, "source": trial.source, "target": trial.target})
        row: dict[str, Any] = {"id": trial.id, "seed": trial.seed, "item": trial.item, "source": trial.source,
                               "target": trial.target, "perturbation": (trial.perturbation or {}).get("kind", ""),
                               "lighting": trial.lighting, "camera_noise": trial.camera_noise,
                               "skill_code": rec["result"].code.value, "final_location": rec["final_location"],
                               "label": rec["label"]}
        for name, factory in monitors.items():
            mon = factory(rec["calibration"])
            if i == 0:  # first OpenCV / torch / HTTP call pays one-off set-up costs; not a check
                try:
                    mon.verify(task, rec["before"], rec["during"], rec["after"])
                except Exception:
                    pass
            try:
                ver = mon.verify(task, rec["before"], rec["during"], rec["after"])
                row[f"{name}_achieved"], row[f"{name}_ms"] = ver.achieved, ver.latency_s * 1000
                row[f"{name}_state_update"] = ver.verdict.state_update
                if name == "cascade":
                    row["cascade_decided_by"] = ver.details.get("decided_by", "")
            except Exception as exc:  # a failed check counts as "not achieved"; it is listed
                row[f"{name}_achieved"], row[f"{name}_ms"] = None, None
                row[f"{name}_error"] = f"{type(exc).__name__}: {exc}"
        rows.append(row)
        marks = " ".join(f"{n}={'ok' if row.get(f'{n}_achieved') is row['label'] else 'MISS'}" for n in monitors)
        print(f"  {trial.id:>16} {trial.item:>8} {trial.source:>6}->{trial.target:<6} "
              f"{row['perturbation'] or 'nominal':<22} label={int(row['label'])} {marks} "
              f"cascade {row.get('cascade_ms') or 0:5.1f} ms by {row.get('cascade_decided_by', '')}", flush=True)
    live: list[dict[str, Any]] = []
    if not args.no_live:
        from omniact_sdk.monitors.fast import FastMonitor

        # The live watch reads depth as the cameras give it: the fixed cameras' and the wrist's (the depth
        # watch); with --no-depth the hue watch runs, as on a rig without depth.
        live_depth = () if args.no_depth else tuple(ts.cameras)
        for trial in [t for t in trials if t.preempt]:
            res = sim.run_live_trial(trial, ts.cameras, ts.width, ts.height, args.rate, lambda cal: FastMonitor(cal),
                                     depth=live_depth)
            res.update(id=trial.id, item=trial.item, perturbation=(trial.perturbation or {}).get("kind", ""))
            live.append(res)
            print(f"  live {trial.id:>16} {trial.item:>8} {res['perturbation'] or 'nominal':<16} {res['code']:<10} "
                  f"anomaly={res['anomaly']} latency={_r(res['preemption_ms'], 1)} ms"
                  + (" (the pick had failed by itself)" if res["preempted"] and res["lost_by_itself"]
                     and res["preemption_ms"] is None else ""), flush=True)
    perturbed = [r for r in live if r["perturbation"]]
    lat = [r["preemption_ms"] for r in perturbed if r["preempted"] and r["preemption_ms"] is not None]
    result = {
        "monitors": {name: _scores(rows, name) for name in monitors},
        "preemption_ms_median": _r(_pct(lat, 0.5), 1),
        "preemption_ms_p95": _r(_pct(lat, 0.95), 1),
        "trials": len(rows),
    }
    nominal_live = [r for r in live if not r["perturbation"]]
    # Halted before the perturbation fired: a false alarm, not a detection.
    early = [r for r in perturbed if r["preempted"] and r["preemption_ms"] is None]
    decided = [r.get("cascade_decided_by", "") for r in rows if "cascade_decided_by" in r]
    details = {
        "set": ts.name, "description": ts.description, "monitor_rate_hz": args.rate,
        "positives": sum(r["label"] for r in rows), "negatives": sum(not r["label"] for r in rows),
        "natural_failures": sum(1 for r in rows if not r["perturbation"] and not r["label"]),
        "threads": "cv2 and torch limited to 1 thread (one core per check)",
        "depth_cameras": list(depth), "left_out": skipped,
        "cascade_tier_share": {k: round(decided.count(k) / len(decided), 3) for k in sorted(set(decided))}
        if decided else {},
        "live_runs": len(live),
        "preempted": f"{len(lat)}/{len(perturbed)} perturbed live runs halted after the onset",
        "not_preempted": [r["id"] for r in perturbed if not r["preempted"]],
        # A halt is false unless the oracle says the pick had already failed by itself (the object held,
        # then dropped; or the fingers closed on nothing): such a run was rightly halted.
        "false_preemptions": f"{sum(r['preempted'] and not r.get('lost_by_itself') for r in nominal_live)}/"
                             f"{len(nominal_live)} nominal live runs, "
                             f"{sum(not r.get('lost_by_itself') for r in early)}/{len(perturbed)} perturbed live "
                             f"runs halted before the onset",
        "natural_failures_halted": [r["id"] for r in nominal_live + early
                                    if r["preempted"] and r.get("lost_by_itself")],
        "watch_check_ms_median": _r(statistics.median([r["check_ms_median"] for r in live if r["check_ms_median"]]), 3)
        if any(r["check_ms_median"] for r in live) else None,
        "preemption_ms_max": _r(max(lat), 1) if lat else None,
        "preemption_by_perturbation": {
            k: {"median": _r(_pct(v, 0.5), 1), "p95": _r(_pct(v, 0.95), 1), "n": len(v)}
            for k in sorted({r["perturbation"] for r in perturbed})
            for v in [[r["preemption_ms"] for r in perturbed if r["perturbation"] == k and r["preempted"]
                       and r["preemption_ms"] is not None]]},
        # The slip's physics apart from the monitor: the grip force drops (the onset), the object slides and
        # leaves the fingers (the oracle), the halt comes after.
        "slip_physics_ms": {
            key: {"median": _r(_pct(v, 0.5), 1), "p95": _r(_pct(v, 0.95), 1), "n": len(v)}
            for key in ("onset_to_release_ms", "release_to_halt_ms")
            for v in [[r[key] for r in perturbed if r["perturbation"] == "slip_after_lift" and r["preempted"]
                       and r["preemption_ms"] is not None and r.get(key) is not None]]},
        "by_perturbation": _by(rows, list(monitors), "perturbation"),
        "by_item": _by(rows, list(monitors), "item"),
        "live_watch": "hue (no depth)" if args.no_depth else "depth (wrist and fixed depth cameras)",
        "live": live, "wall_s": round(time.perf_counter() - t_all, 1), "machine": f"{os.cpu_count()} cores",
        "errors": [{"id": r["id"], **{k: v for k, v in r.items() if k.endswith("_error")}}
                   for r in rows if any(k.endswith("_error") for k in r)],
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.live_only:
        result, details = _merge_live(out, fname, result, details)
    (out / fname).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    stem = fname[:-5]
    (out / f"{stem}_details.json").write_text(json.dumps(details, indent=2) + "\n", encoding="utf-8")
    if not args.live_only:  # a live-only run leaves the trials file of the verification run as it is
        with open(out / f"{stem}_trials.csv", "w", newline="", encoding="utf-8") as fh:
            keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in rows[0], k)) if rows else []
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            for r in rows:
                w.writerow({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})
    print(f"\n{ts.name}: {'monitor':<10}{'TP':>4}{'FN':>4}{'FP':>4}{'TN':>4}{'F1':>8}{'median ms':>11}{'p95 ms':>9}")
    for name, sc in result["monitors"].items():
        print(f"{'':<{len(ts.name) + 2}}{name:<10}{sc['tp']:>4}{sc['fn']:>4}{sc['fp']:>4}{sc['tn']:>4}{sc['f1']:>8.3f}"
              f"{sc['latency_ms_median'] or 0:>11.2f}{sc['latency_ms_p95'] or 0:>9.2f}")
    print(f"cascade tier share: {details['cascade_tier_share']}")
    print(f"preemption (onset -> halted, sim time, {args.rate:g} Hz): median {result['preemption_ms_median']} ms, "
          f"p95 {result['preemption_ms_p95']} ms; {details['preempted']}; false preemptions "
          f"{details['false_preemptions']}")
    print(f"wrote {out / fname}")
    return {"set": ts.name, "file": fname, **result, "cascade_tier_share": details["cascade_tier_share"],
            "false_preemptions": details["false_preemptions"]}


LIVE_RESULT = ("preemption_ms_median", "preemption_ms_p95")
LIVE_DETAILS = ("monitor_rate_hz", "live_runs", "preempted", "not_preempted", "false_preemptions",
                "natural_failures_halted", "slip_physics_ms", "watch_check_ms_median", "preemption_ms_max",
                "preemption_by_perturbation", "live_watch", "live")


def _merge_live(out: Path, fname: str, result: dict[str, Any], details: dict[str, Any]
                ) -> tuple[dict[str, Any], dict[str, Any]]:
    """``--live-only``: the live runs' keys of this run over the set's earlier results (the
    verification numbers stay those of the run that wrote them; ``live_rerun`` says so)."""
    stem = fname[:-5]
    try:
        old = json.loads((out / fname).read_text(encoding="utf-8"))
        old_details = json.loads((out / f"{stem}_details.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise SystemExit(f"--live-only updates earlier results: {out / fname} and its details are needed") from None
    old.update({k: result[k] for k in LIVE_RESULT})
    old_details.update({k: details[k] for k in LIVE_DETAILS if k in details})
    old_details["live_rerun"] = {"wall_s": details["wall_s"], "machine": details["machine"],
                                 "note": "live runs rerun alone (--live-only); monitors, per-kind and per-item "
                                         "scores and the trials file are from the earlier full run"}
    return old, old_details


def main(argv: Optional[list[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="omniact bench monitor", description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="8 trials, 3 of them live (CI smoke, under a minute or two)")
    p.add_argument("--set", default="extended,wide",
                   help="built-in trial sets, comma-separated: extended, wide, balanced20 (default: both "
                        "evaluation sets, extended and wide)")
    p.add_argument("--trials", help="a trial file (JSON, see omniact_bench/benchmarks/monitor_cases.py)")
    p.add_argument("--out", default="benchmarks/results", help="results folder")
    p.add_argument("--rate", type=float, default=10.0, help="monitor rate of the live runs (Hz)")
    p.add_argument("--no-live", action="store_true", help="skip the live preemption runs")
    p.add_argument("--live-only", action="store_true",
                   help="only the live preemption runs; their numbers replace the live keys of the set's "
                        "existing results under --out (the verification numbers stay)")
    p.add_argument("--no-depth", action="store_true", help="render no depth (the depth tier then abstains)")
    p.add_argument("--no-learned", action="store_true", help="leave the learned tier out")
    p.add_argument("--checkpoint", default="", help="learned-model checkpoint (default: the shipped one)")
    p.add_argument("--limit", type=int, default=0, help="run only the first N trials of each set")
    p.add_argument("--vlm-url", default=os.environ.get("OMNIACT_VLM_URL", ""),
                   help="OpenAI-compatible vision endpoint: adds the vlm tier (alone and in the cascade)")
    p.add_argument("--vlm-model", default="default")
    p.add_argument("--vlm-timeout", type=float, default=30.0)
    p.add_argument("--confirm", choices=["always", "uncertain", "never"], default="uncertain",
                   help="when the cascade asks the VLM")
    args = p.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        from . import sim_trials  # noqa: F401
    except ImportError as exc:  # pragma: no cover - message for users without the plugin
        print(f"the monitor benchmark needs the MuJoCo plugin: pip install -e plugins/sim_mujoco ({exc})")
        return 2
    try:
        import cv2  # (the fast pixel tier; without it every check would fail and F1 read 0)
    except ImportError:
        print("omniact bench monitor: the fast pixel monitor needs OpenCV: "
              "pip install 'omniact-sdk[cv]' (opencv-python-headless)", file=sys.stderr)
        return 2
    cv2.setNumThreads(1)  # "per check on one core"
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    monitors, skipped = _monitors(args)
    for line in skipped:
        print(f"left out: {line}", file=sys.stderr)
    summary = [_run_set(args, ts, fname, monitors, skipped) for ts, fname in _select(args)]
    if len(summary) > 1:
        out = Path(args.out) / "monitor_sets.json"
        out.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        print(f"wrote {out} (every set of this run)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
