"""Data and training for the monitor's learned verdict model
(:mod:`omniact_sdk.monitors.learned`).

``generate`` runs pick-and-place episodes in the MuJoCo tabletop on the
training seed range only (``SEED_RANGES["train"]``, disjoint from both
evaluation sets), with domain randomisation: object colours (any hue, white,
black), lighting 0.5-1.5, camera noise 0-14, camera pose jitter (about 1 cm
and 1 degree, applied after the calibration is taken, as a bumped camera
would be), every object class and failure kind. The oracle labels each
episode (achieved = the object ends in the target); the model's input crops
are stored, not the frames.

``train`` fits the CNN on those files (torch, CPU, at most 2 threads) with a
progress bar and writes the checkpoint with the command that made it.

    nice -n 10 python benchmarks/monitor_learned.py generate --episodes 480 --out /tmp/monitor-learned
    nice -n 10 python benchmarks/monitor_learned.py train --data /tmp/monitor-learned --epochs 40 \\
        --out omniact_sdk/monitors/data/verdict_cnn.pt
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import random
import sys
import time
from pathlib import Path
from typing import Any, Optional

FAILURES = (None, None, None, None, "remove_object", "slip_after_lift", "displace_before_grasp", "missing_at_start")
LIGHTING = (0.5, 1.5)
NOISE = (0.0, 14.0)


def _colour(rng: random.Random) -> tuple[float, float, float, float]:
    import colorsys

    r = rng.random()
    if r < 0.25:
        g = rng.uniform(0.82, 0.98)
        return (g, g, min(1.0, g + rng.uniform(0, 0.05)), 1.0)
    if r < 0.5:
        g = rng.uniform(0.04, 0.2)
        return (g, g, g + rng.uniform(0, 0.03), 1.0)
    c = colorsys.hsv_to_rgb(rng.random(), rng.uniform(0.45, 1.0), rng.uniform(0.45, 1.0))
    return (c[0], c[1], c[2], 1.0)


def _jitter_cameras(world: Any, rng: random.Random) -> None:
    import mujoco
    import numpy as np

    m = world.model
    for cid in range(m.ncam):
        if m.camera(cid).name == "wrist":
            continue
        m.cam_pos[cid] += np.array([rng.gauss(0, 0.01) for _ in range(3)])
        axis = np.array([rng.gauss(0, 1) for _ in range(3)])
        angle = math.radians(rng.uniform(0, 1.2))
        dq = np.zeros(4)
        mujoco.mju_axisAngle2Quat(dq, axis / (np.linalg.norm(axis) + 1e-9), angle)
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, m.cam_quat[cid].copy(), dq)
        m.cam_quat[cid] = q


def episode(index: int, cameras: tuple[str, ...] = ("front", "side"), size: tuple[int, int] = (320, 240)
            ) -> dict[str, Any]:
    """One randomised training episode -> the model's input and the oracle's label."""
    from omniact_bench.benchmarks.monitor_cases import REMOTE_LAYOUT, SEED_RANGES, TARGETS, WIDE_ITEMS
    from omniact_bench.benchmarks.sim_trials import condition_world, frame_set
    from omniact_sdk.monitors.base import WatchTask
    from omniact_sdk.monitors.learned import features
    from omniact_sim_mujoco.calibration import scene_calibration
    from omniact_sim_mujoco.episodes import run_pick_episode
    from omniact_sim_mujoco.expert import resolve_item
    from omniact_sim_mujoco.perturb import Perturbation
    from omniact_sim_mujoco.scene import tabletop_scene
    from omniact_sim_mujoco.tabletop import TabletopWorld

    rng = random.Random(f"monitor-learned:{index}")
    lo, hi = SEED_RANGES["train"]
    seed = rng.randrange(lo, hi)
    item, source = rng.choice(WIDE_ITEMS)
    target = rng.choice([t for t in TARGETS if t != source])
    scene = tabletop_scene(seed, REMOTE_LAYOUT if item == "remote" else None)
    objs = [o.model_copy(update={"rgba": _colour(rng)}) if rng.random() < 0.6 else o for o in scene.objects]
    scene = scene.model_copy(update={"objects": tuple(objs)})
    world = TabletopWorld(scene, seed=seed)
    try:
        cal = scene_calibration(world, list(cameras), [], *size)
        obj = resolve_item(world, item, source) or item
        spec = next(o for o in world.scene.objects if o.name == obj)
        rgba = spec.rgba or spec.geometry.rgba
        _jitter_cameras(world, rng)
        condition_world(world, round(rng.uniform(*LIGHTING), 2), rng.choice([0.0, 0.0, rng.uniform(*NOISE)]))
        failure = rng.choice(FAILURES)
        pert: Optional[dict[str, Any]] = None
        if failure == "missing_at_start":
            pert = {"kind": failure, "target": obj}
        elif failure == "displace_before_grasp":
            pert = {"kind": failure, "magnitude": rng.uniform(0.04, 0.10)}
        elif failure == "remove_object":
            pert = {"kind": failure, "phase": rng.choice(["lift", "carry"]), "delay": rng.uniform(0.0, 0.8)}
        elif failure == "slip_after_lift":
            pert = {"kind": failure, "phase": "carry", "delay": rng.uniform(0.0, 0.9)}
        ep = run_pick_episode(world, item, source, target, perturbations=[Perturbation(**pert)] if pert else [],
                              cameras=cameras, size=size, capture_phases=False)
        task = WatchTask("pick_and_place", {"item_name": item, "source": source, "target": target})
        rgb = tuple(int(round(255 * v)) for v in rgba[:3])
        crops, colour = features(cal, task, frame_set(ep.frames[0].images, 0.0),
                                 frame_set(ep.final.images, ep.final.sim_time), rgb)  # type: ignore[arg-type]
        return {"crops": crops, "rgb": colour, "label": ep.oracle.location(obj) == target,
                "meta": {"index": index, "seed": seed, "item": item, "source": source, "target": target,
                         "failure": failure or "", "rgb": list(rgb)}}
    finally:
        world.close()


def generate(args: argparse.Namespace) -> int:
    import numpy as np

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(args.start, args.start + args.episodes)]
    chunk = args.chunk
    t0 = time.perf_counter()
    bar = _bar(len(todo), "episodes")
    for c0 in range(0, len(todo), chunk):
        idx = todo[c0:c0 + chunk]
        path = out / f"chunk_{idx[0]:06d}.npz"
        if path.exists():
            bar.update(len(idx))
            continue
        recs = []
        for i in idx:
            recs.append(episode(i))
            bar.update(1)
        np.savez_compressed(path, crops=np.stack([r["crops"] for r in recs]).astype(np.float16),
                            rgb=np.stack([r["rgb"] for r in recs]), label=np.array([r["label"] for r in recs]),
                            meta=json.dumps([r["meta"] for r in recs]))
    bar.close()
    print(f"{len(todo)} episodes in {time.perf_counter() - t0:.0f} s -> {out}")
    return 0


class _Bar:
    """tqdm when installed (the monitor-learned extra has it), else a line per 10%."""

    def __init__(self, total: int, unit: str) -> None:
        try:
            from tqdm import tqdm

            self._t: Any = tqdm(total=total, unit=unit[:-1] if unit.endswith("s") else unit, file=sys.stderr)
        except ImportError:
            self._t = None
        self.total, self.n, self.unit = total, 0, unit

    def update(self, k: int) -> None:
        if self._t is not None:
            self._t.update(k)
            return
        before = self.n * 10 // max(self.total, 1)
        self.n += k
        if self.n * 10 // max(self.total, 1) != before:
            print(f"  {self.n}/{self.total} {self.unit}", file=sys.stderr, flush=True)

    def set(self, text: str) -> None:
        if self._t is not None:
            self._t.set_postfix_str(text)

    def close(self) -> None:
        if self._t is not None:
            self._t.close()


def _bar(total: int, unit: str) -> _Bar:
    return _Bar(total, unit)


def load(data: str) -> tuple[Any, Any, Any, list[dict[str, Any]]]:
    import numpy as np

    files = sorted(glob.glob(os.path.join(data, "chunk_*.npz")))
    if not files:
        raise SystemExit(f"no chunk_*.npz under {data}: run `generate` first")
    crops, rgb, label, meta = [], [], [], []
    for f in files:
        z = np.load(f)
        crops.append(z["crops"].astype(np.float32))
        rgb.append(z["rgb"])
        label.append(z["label"])
        meta += json.loads(str(z["meta"]))
    return np.concatenate(crops), np.concatenate(rgb), np.concatenate(label).astype(np.float32), meta


def train(args: argparse.Namespace) -> int:
    import numpy as np

    from omniact_sdk.monitors.learned import VerdictNet, require_torch

    torch = require_torch()
    torch.set_num_threads(min(2, max(1, args.threads)))
    torch.manual_seed(args.seed)
    crops, rgb, label, meta = load(args.data)
    n = len(label)
    order = np.random.default_rng(args.seed).permutation(n)
    n_val = max(1, int(n * args.val)) if n > 4 else 0
    val, tr = order[:n_val], order[n_val:]
    net = VerdictNet()
    opt = torch.optim.Adam(net.parameters(), lr=args.lr, weight_decay=1e-4)
    X, C, Y = torch.from_numpy(crops), torch.from_numpy(rgb), torch.from_numpy(label)
    steps = args.steps or args.epochs * max(1, math.ceil(len(tr) / args.batch))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=steps)
    pos = float(Y[tr].mean()) if len(tr) else 0.5
    lossf = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor((1 - pos) / max(pos, 1e-3)))
    rng = np.random.default_rng(args.seed + 1)
    bar = _bar(steps, "steps")
    t0 = time.perf_counter()
    net.train()
    for step in range(steps):
        b = torch.from_numpy(rng.choice(tr, size=min(args.batch, len(tr)), replace=len(tr) < args.batch))
        x = X[b].clone()
        if rng.random() < 0.5:  # a mirrored scene is as plausible (the crops flip together)
            x = torch.flip(x, dims=[-1])
        # Light colour and level: one gain per colour channel and camera, the same on all its crops.
        gain = torch.empty(len(b), x.shape[1], 1, 3, 1, 1).uniform_(0.85, 1.15).repeat(1, 1, 4, 1, 1, 1)
        x = (x + 1) * gain.reshape(len(b), x.shape[1], 12, 1, 1) - 1 + 0.04 * torch.randn_like(x)
        x = x * (X[b].abs().sum(dim=(2, 3, 4), keepdim=True) > 0)  # absent cameras stay absent
        loss = lossf(net(x, C[b]), Y[b])
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        bar.update(1)
        if step % 20 == 0:
            bar.set(f"loss {float(loss.detach()):.3f}")
    bar.close()
    net.eval()
    acc = None
    if n_val:
        with torch.inference_mode():
            pv = torch.sigmoid(net(X[val], C[val])) >= 0.5
        acc = float((pv.float() == Y[val]).float().mean())
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta_out = {"command": " ".join(["python benchmarks/monitor_learned.py"] + (args.argv or [])),
                "episodes": n, "val_episodes": int(n_val), "val_accuracy": acc, "steps": steps,
                "train_seconds": round(time.perf_counter() - t0, 1), "positives": int(label.sum())}
    torch.save({"model": {k: v.detach().clone() for k, v in net.state_dict().items()}, "meta": meta_out}, out)
    print(json.dumps(meta_out, indent=1))
    print(f"wrote {out} ({out.stat().st_size / 1024:.0f} KiB)")
    return 0


def main(argv: Optional[list[str]] = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate", help="render and label randomised training episodes")
    g.add_argument("--episodes", type=int, default=480)
    g.add_argument("--start", type=int, default=0, help="first episode index (episodes are deterministic)")
    g.add_argument("--chunk", type=int, default=40, help="episodes per file (a rerun skips finished files)")
    g.add_argument("--out", default=os.path.join("/tmp", "monitor-learned"))
    t = sub.add_parser("train", help="fit the CNN and write the checkpoint")
    t.add_argument("--data", default=os.path.join("/tmp", "monitor-learned"))
    t.add_argument("--epochs", type=int, default=40)
    t.add_argument("--steps", type=int, default=0, help="train this many steps instead (CI smoke: a few)")
    t.add_argument("--batch", type=int, default=64)
    t.add_argument("--lr", type=float, default=3e-3)
    t.add_argument("--val", type=float, default=0.15, help="share of the episodes held out")
    t.add_argument("--threads", type=int, default=2, help="torch threads (at most 2)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", default="omniact_sdk/monitors/data/verdict_cnn.pt")
    args = p.parse_args(argv)
    args.argv = list(argv if argv is not None else sys.argv[1:])
    return generate(args) if args.cmd == "generate" else train(args)


if __name__ == "__main__":
    sys.exit(main())
