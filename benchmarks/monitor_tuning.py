"""Tune the fast monitor's watch thresholds offline, on seeds of their own.

The live preemption runs of ``omniact bench monitor`` take real time and see
one sampling phase each. For tuning, this script records open-loop
pick-and-place episodes at 50 Hz (every camera, every 20 ms of sim time) on
seeds drawn from their own generator (never the benchmark's), then replays
each recording through :class:`~omniact_sdk.monitors.fast.FastWatch` at 10 Hz
from five sampling phases (0, 20, ..., 80 ms), exactly as the executor feeds
it frames. It reports, per setting: false alarms on nominal runs, slips and
removals missed, and detection latency (onset to the sample that raised the
anomaly, plus the check's own time; the halt itself adds a few ms live).

    python benchmarks/monitor_tuning.py record --seed tune-monitor-rules:B --nominal 20 --slip 24 --remove 10
    python benchmarks/monitor_tuning.py record --seed tune-monitor-rules:C --nominal 24 --slip 16 --remove 0
    python benchmarks/monitor_tuning.py replay                       # defaults
    python benchmarks/monitor_tuning.py replay --set slip_drop=0.2 --set still_px=3

The two ``record`` lines are the sets the hue watch's defaults were chosen on
(B first; C, recorded later, checked them); recordings are skipped when their
files exist, so give each set its own ``--dir``.

The depth watch (:mod:`omniact_sdk.monitors.fast.depth_watch`) was tuned on
depth-only recordings (front, side and wrist depth at half resolution, about
45 MB each) of :func:`tuning_trial` trials: seeds from the training and
tuning range only, every class incl. the white bowls and the black remote:

    python benchmarks/monitor_tuning.py record --depth --dir /tmp/t25/A --seed tune-depth-watch:A --nominal 24 --slip 24 --remove 12
    python benchmarks/monitor_tuning.py record --depth --dir /tmp/t25/B --seed tune-depth-watch:B --nominal 0 --slip 16 --remove 8
    python benchmarks/monitor_tuning.py record --depth --dir /tmp/t25/C --seed tune-depth-watch:C --nominal 30 --slip 0 --remove 0
    python benchmarks/monitor_tuning.py replay --dir /tmp/t25/A --verbose

Recordings are large (about 400 MB each, raw frames) and go to ``--dir``
(default: a folder under the system temp dir); they are not kept in the repo.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional

CAMS = ("front", "side", "wrist")
W, H = 320, 240
KINDS = {"nominal": None, "slip": "slip_after_lift", "remove": "remove_object"}


def tuning_trial(rng: random.Random, tid: str, failure: Optional[str]) -> Any:
    """A trial for the depth watch's tuning: seeds from the training and tuning range only
    (``SEED_RANGES["train"]``), every class incl. the white bowls and the black remote, and
    conditions inside what training saw (lighting 0.5-1.5, noise <= 14, slips and removals
    0-0.9 s into their phase), so the wide evaluation set stays wider than tuning."""
    from omniact_bench.benchmarks.monitor_cases import REMOTE_LAYOUT, SEED_RANGES, TARGETS, WIDE_ITEMS, Trial

    item, source = rng.choice(WIDE_ITEMS)
    target = rng.choice([t for t in TARGETS if t != source])
    pert = None
    if failure == "remove_object":
        pert = {"kind": failure, "phase": rng.choice(["lift", "carry", "carry"]), "delay": round(rng.uniform(0, 0.9), 2)}
    elif failure == "slip_after_lift":
        pert = {"kind": failure, "phase": "carry", "delay": round(rng.uniform(0, 0.9), 2)}
    lo, hi = SEED_RANGES["train"]
    return Trial(id=tid, seed=rng.randrange(lo, hi), item=item, source=source, target=target, perturbation=pert,
                 lighting=round(rng.uniform(0.5, 1.5), 2), camera_noise=rng.choice([0.0, 4.0, 8.0, 14.0]),
                 preempt=True, objects=REMOTE_LAYOUT if item == "remote" else None)


def record(trial: Any, out: Path, depth_only: bool = False) -> dict[str, Any]:
    import numpy as np

    from omniact_bench.benchmarks import sim_trials as sim
    from omniact_sdk.skills import SkillContext
    from omniact_sim_mujoco.expert import resolve_item
    from omniact_sdk.physical import PickAndPlaceParams
    from omniact_sim_mujoco.tabletop import container_of
    from omniact_sim_mujoco.world import SimWorld

    world = SimWorld.tabletop(trial.seed, layout=trial.layout())
    devices = sim.sim_rig(world, CAMS, W, H)
    try:
        cal = sim.scene_calibration(world, ["front", "side"], ["wrist"], W, H, depth=["front", "side"],
                                    wrist_depth=["wrist"])
        obj = resolve_item(world, trial.item, trial.source) or trial.item
        sim.condition_world(world, trial.lighting, trial.camera_noise)
        for pert in sim.trial_perturbations(world, trial):
            world.perturbations.schedule(pert)
        frames: list[Any] = []
        depths: list[Any] = []
        meta: list[dict[str, Any]] = []
        phase = {"name": "start"}
        world.phase_listeners.append(lambda name, t: phase.__setitem__("name", name))
        next_at = [0.0]
        tick = world.tick

        def grab() -> None:
            # Depth at half resolution, float16 (0.5 mm at 1 m): what the watch reads with step 2.
            depths.append(np.stack([world.render_depth(c, W, H)[::2, ::2].astype(np.float16) for c in CAMS]))
            if not depth_only:
                frames.append(np.stack([world.render(c, W, H) for c in CAMS]))
            meta.append({"t": round(world.time, 4), "phase": phase["name"], "loc": container_of(world, obj),
                         "held": world.gripper.held_object() == obj})

        def recording_tick() -> None:
            tick()
            if world.time >= next_at[0] - 1e-9:
                next_at[0] += 0.02
                grab()

        world.tick = recording_tick  # type: ignore[method-assign]
        grab()
        skill = sim.open_loop_pick_and_place()
        res = skill.execute(PickAndPlaceParams(item_name=trial.item, source=trial.source, target=trial.target),
                            SkillContext(devices=devices))
        world.run_for(0.6)
        grab()
        kinds = {"remove_object", "slip_after_lift"}
        onset = next((e.sim_time for e in world.oracle().perturbations if e.kind in kinds), None)
        info = {"trial": trial.model_dump(), "calibration": cal.model_dump(), "onset": onset,
                "code": res.code.value, "final": container_of(world, obj), "meta": meta}
        if frames:
            np.save(str(out) + ".npy", np.stack(frames))
        np.save(str(out) + ".depth.npy", np.stack(depths))
        (Path(str(out) + ".json")).write_text(json.dumps(info), encoding="utf-8")
        return info
    finally:
        for d in devices.values():
            d.shutdown()
        world.close()


def failed(info: dict[str, Any]) -> bool:
    """A perturbed run whose object really left the gripper before the place and missed the target."""
    onset = info["onset"]
    after = [m for m in info["meta"] if m["t"] >= onset]
    place_t = next((m["t"] for m in after if m["phase"] in ("place", "release", "retreat")), float("inf"))
    dropped = any(not m["held"] for m in after if m["t"] < place_t)
    return dropped and info["final"] != info["trial"]["target"]


def replay(base: str, options: dict[str, Any], period: float = 0.1) -> list[tuple[float, Any]]:
    import numpy as np

    from omniact_bench.benchmarks.sim_trials import frame_set
    from omniact_sdk.monitors.base import WatchTask
    from omniact_sdk.monitors.fast import FastMonitor

    info = json.loads(Path(base + ".json").read_text(encoding="utf-8"))
    colour = Path(base + ".npy")
    frames = np.load(str(colour), mmap_mode="r") if colour.exists() else None
    depth = np.load(base + ".depth.npy", mmap_mode="r") if Path(base + ".depth.npy").exists() else None
    times = np.array([m["t"] for m in info["meta"]])
    tr = info["trial"]
    task = WatchTask("pick_and_place", {"item_name": tr["item"], "source": tr["source"], "target": tr["target"]})

    def frameset(i: int) -> dict[str, Any]:
        images = {} if frames is None else {c: np.asarray(frames[i][k]) for k, c in enumerate(CAMS)}
        if depth is not None:
            images.update({f"{c}_depth": np.asarray(depth[i][k], dtype=np.float32) for k, c in enumerate(CAMS)})
        return frame_set(images, float(times[i]))

    out = []
    for phase in (0.0, 0.02, 0.04, 0.06, 0.08):
        watch = FastMonitor(info["calibration"], **options).begin(task, frameset(0))
        t, found, ms = phase, None, []
        while t <= times[-1]:
            i = int(np.searchsorted(times, t - 1e-6))
            t0 = time.perf_counter()
            anomaly = watch.check(frameset(i))
            ms.append((time.perf_counter() - t0) * 1000)
            if anomaly is not None:
                found = (float(times[i]), anomaly.kind)
                break
            t += period
        out.append((statistics.median(ms), found))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("command", choices=["record", "replay"])
    p.add_argument("--dir", default=os.path.join(tempfile.gettempdir(), "omniact-monitor-tuning"))
    p.add_argument("--nominal", type=int, default=20)
    p.add_argument("--slip", type=int, default=24)
    p.add_argument("--remove", type=int, default=10)
    p.add_argument("--seed", default="tune-monitor-rules:B", help="seeds the tuning trials (not a benchmark seed)")
    p.add_argument("--limit", type=int, default=0, help="replay only the first N recordings")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a FastMonitorSettings option")
    p.add_argument("--verbose", action="store_true", help="replay: each recording's detections")
    p.add_argument("--depth", action="store_true",
                   help="record: depth only (front, side, wrist; the depth watch's input), on tuning_trial() "
                        "trials (training-range seeds, every class); replay: from the depth recordings")
    args = p.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    folder = Path(args.dir)
    if args.command == "record":
        folder.mkdir(parents=True, exist_ok=True)
        from omniact_bench.benchmarks.monitor_cases import _trial

        rng = random.Random(args.seed)
        plan = [("nominal", args.nominal), ("slip", args.slip), ("remove", args.remove)]
        specs = [kind for kind, n in plan for _ in range(n)]
        for i, kind in enumerate(specs):
            trial = (tuning_trial(rng, f"tune-{i:03d}-{kind}", KINDS[kind]) if args.depth
                     else _trial(rng, f"tune-{i:03d}-{kind}", KINDS[kind], True, True))
            out = folder / trial.id
            if Path(str(out) + ".json").exists():
                continue
            info = record(trial, out, depth_only=args.depth)
            print(f"{trial.id} {trial.item} {trial.source}->{trial.target} {info['code']} ends in {info['final']}",
                  flush=True)
        return 0
    options: dict[str, Any] = {}
    for item in args.set:
        name, _, value = item.partition("=")
        options[name] = value if name == "watch" else float(value) if "." in value else int(value)
    latency: dict[str, list[float]] = {"slip_after_lift": [], "remove_object": []}
    alarms, missed = [], []
    paths = sorted(glob.glob(str(folder / "*.json")))
    if not paths:
        print(f"no recordings in {folder}: run the record command first")
        return 2
    for path in paths[: args.limit or None]:
        base = path[:-5]
        info = json.loads(Path(path).read_text(encoding="utf-8"))
        onset, name = info["onset"], Path(base).name
        kind = (info["trial"]["perturbation"] or {}).get("kind")
        found_all = replay(base, options)
        if args.verbose:
            print(f"{name:<20} {info['trial']['item']:>8} onset {onset} failed {failed(info) if onset else '-'}: "
                  + ", ".join("-" if f is None else f"{(f[0] - (onset or 0)) * 1000:.0f} ms {f[1]}"
                              for _, f in found_all))
        for ms, found in found_all:
            if onset is None or (found is not None and found[0] < onset):
                if found is not None:
                    alarms.append(f"{name} at {found[0]:.2f} s ({found[1]})")
            elif kind in latency and failed(info):
                if found is None:
                    missed.append(name)
                else:
                    latency[kind].append((found[0] - onset) * 1000 + ms)
    for kind, values in latency.items():
        if values:
            values.sort()
            p95 = values[min(len(values) - 1, round(0.95 * (len(values) - 1)))]
            print(f"{kind:<16} n={len(values):<3} median {statistics.median(values):5.0f} ms  p95 {p95:5.0f} ms  "
                  f"max {values[-1]:5.0f} ms")
    print(f"false alarms: {len(alarms)}" + "".join(f"\n  {a}" for a in alarms))
    print(f"missed (sampling phases): {len(missed)}" + "".join(f"\n  {m}" for m in sorted(set(missed))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
