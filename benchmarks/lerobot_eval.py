"""The learned pick_and_place next to the scripted expert, in the MuJoCo tabletop.

Both executors run the same core ``pick_and_place`` skill on the same HAL
devices; only ``[settings.skills] pick_and_place`` differs
(``sim_mujoco.scripted_expert`` or ``lerobot``). Seeds are disjoint from the
recorded training episodes (1000-1059). Every run is scored by the oracle
(the object ends in the target) and checked after the fact by the fast visual
monitor (``FastMonitor.verify`` on the front and side cameras), so the table
shows, per executor: success, claimed success, silent failures (the skill
claims success, the world says otherwise) and how many of those the monitor's
post-check caught, plus its false alarms.

    nice -n 5 .venv/bin/python benchmarks/lerobot_eval.py --out benchmarks/results/lerobot_eval.json --checkpoint act_cup_basket_features \
        --seeds 20 --executors policy,expert
    nice -n 5 .venv/bin/python benchmarks/lerobot_eval.py --out benchmarks/results/lerobot_eval.json --timing-only

``--checkpoint act_cup_basket_features`` evaluates the detector-features variant
(``benchmarks/results/lerobot_eval.json``); the image-only ``act_cup_basket``
result is ``benchmarks/results/lerobot_eval_images.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Optional

os.environ.setdefault("MUJOCO_GL", "egl")

PERTURBATIONS: list[Optional[dict[str, Any]]] = [
    {"kind": "displace_before_grasp", "phase": "grasp", "magnitude": 0.05},
    {"kind": "slip_after_lift", "phase": "carry"},
    {"kind": "camera_noise", "magnitude": 10.0},
    {"kind": "lighting_change", "magnitude": 0.6},
]


def run_one(executor: str, seed: int, perturbation: Optional[dict[str, Any]], checkpoint: str,
            max_seconds: float, target: str = "basket") -> dict[str, Any]:
    import torch

    from omniact_bench.benchmarks.sim_trials import frame_set, scene_calibration
    from omniact_sdk.monitors import FastMonitor, WatchTask
    from omniact_sdk.physical import PickAndPlace, PickAndPlaceParams
    from omniact_sdk.physical.strategies import STRATEGY_BOOK, StrategyBook
    from omniact_sdk.skills import SkillContext
    from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper
    from omniact_sim_mujoco.perturb import Perturbation
    from omniact_sim_mujoco.strategies import ScriptedExpertGrasp
    from omniact_sim_mujoco.world import SimWorld

    from omniact_lerobot.strategy import LeRobotGrasp

    torch.set_num_threads(1)
    world = SimWorld.tabletop(seed)
    devices: dict[str, Any] = {"arm": SimArm(world=world, name="arm"),
                               "gripper": SimGripper(world=world, name="gripper")}
    for cam in ("front", "wrist"):
        devices[cam] = SimCamera(SimCameraConfig(camera=cam, width=80, height=64), world=world, name=cam)
    try:
        for d in devices.values():
            d.configure()
            d.activate()
        cal = scene_calibration(world, ["front", "side"], [], 320, 240)
        before = frame_set({c: world.render(c, 320, 240) for c in ("front", "side")}, world.time)
        if perturbation:
            world.perturbations.schedule(Perturbation(**perturbation))
        name = "lerobot" if executor == "policy" else "sim_mujoco.scripted_expert"
        ctx = SkillContext(devices=devices, settings={"skills": {"pick_and_place": name},
                                                      "lerobot": {"checkpoint": checkpoint,
                                                                  "max_seconds": max_seconds}})
        ctx.resources[STRATEGY_BOOK] = StrategyBook([ScriptedExpertGrasp(), LeRobotGrasp()])
        params = PickAndPlaceParams(item_name="cup", source="table", target=target)
        t0, s0 = time.perf_counter(), world.time
        result = PickAndPlace().execute(params, ctx)
        wall, sim = time.perf_counter() - t0, world.time - s0
        world.settle(0.5)
        after = frame_set({c: world.render(c, 320, 240) for c in ("front", "side")}, world.time)
        where = world.oracle().location("cup")
        ver = FastMonitor(cal).verify(WatchTask("pick_and_place", params.model_dump()), before, [], after)
        success = where == target
        return {"executor": executor, "seed": seed, "perturbation": (perturbation or {}).get("kind", ""),
                "code": result.code.value, "claimed": result.ok, "success": success, "final_location": where,
                "silent_failure": result.ok and not success, "monitor_achieved": ver.achieved,
                "wall_s": round(wall, 2), "sim_s": round(sim, 2), "ticks": result.data.get("ticks"),
                "infer_ms_per_tick": result.data.get("infer_ms_per_tick"),
                "infer_ms_max": result.data.get("infer_ms_max"), "message": result.message}
    finally:
        for d in devices.values():
            d.shutdown()
        world.close()


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for ex in ("expert", "policy"):
        for cond in ("clean", "perturbed"):
            mine = [r for r in rows if r["executor"] == ex and bool(r["perturbation"]) == (cond == "perturbed")]
            if not mine:
                continue
            silent = [r for r in mine if r["silent_failure"]]
            entry = {"n": len(mine), "success": round(sum(r["success"] for r in mine) / len(mine), 3),
                     "claimed_success": round(sum(r["claimed"] for r in mine) / len(mine), 3),
                     "silent_failures": len(silent),
                     "silent_caught_by_monitor": sum(1 for r in silent if r["monitor_achieved"] is False),
                     "monitor_false_alarms": sum(1 for r in mine if r["success"] and r["monitor_achieved"] is False),
                     "mean_sim_s": round(statistics.fmean(r["sim_s"] for r in mine), 2),
                     "mean_wall_s": round(statistics.fmean(r["wall_s"] for r in mine), 2),
                     "codes": {c: sum(1 for r in mine if r["code"] == c) for c in sorted({r["code"] for r in mine})}}
            if ex == "policy":
                entry["infer_ms_per_tick_mean"] = round(statistics.fmean(r["infer_ms_per_tick"] for r in mine), 2)
                entry["infer_ms_max"] = round(max(r["infer_ms_max"] for r in mine), 2)
            out[f"{ex}_{cond}"] = entry
    return out


def policy_inputs(checkpoint: str) -> dict[str, Any]:
    """What the checkpoint observes (from its own feature list): no simulator state is among them."""
    from omniact_lerobot.checkpoint import load_policy

    p = load_policy(checkpoint)
    feats = p.ds_features
    return {"observation.state": feats.get("observation.state", {}).get("names"),
            "images": {c: list(hw) for c, hw in p.layout.cameras.items()},
            "observation.environment_state": feats.get("observation.environment_state", {}).get("names"),
            "detector_cameras": list(p.layout.detect[1])}


def time_inference(checkpoint: str, n: int = 60) -> dict[str, Any]:
    """Per-tick cost of the policy on this CPU, outside the simulator: the strategy's own path
    (``build_dataset_frame`` + lerobot's ``predict_action``) on real 64x80 frames; ``model`` forces
    a full ACT forward each time (reset before the call), ``tick`` is the mean over a chunk of
    ticks (one forward, then 4 actions from the queue)."""
    import torch

    from omniact_lerobot._compat import require_lerobot

    require_lerobot()  # before any lerobot import (its shims)
    from lerobot.datasets.utils import build_dataset_frame
    from lerobot.utils.control_utils import predict_action

    from omniact_lerobot.checkpoint import load_policy
    from omniact_lerobot.recorder import observe
    from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper
    from omniact_sim_mujoco.world import SimWorld

    torch.set_num_threads(1)
    p = load_policy(checkpoint)
    world = SimWorld.tabletop(2000)
    arm, gripper = SimArm(world=world, name="arm"), SimGripper(world=world, name="gripper")
    cams = {c: SimCamera(SimCameraConfig(camera=c, width=80, height=64), world=world, name=c) for c in ("front", "wrist")}
    for d in (arm, gripper, *cams.values()):
        d.configure()
        d.activate()
    obs = observe(p.layout, arm, gripper, cams)
    frame = build_dataset_frame(p.ds_features, obs, prefix="observation")

    def call() -> float:
        t0 = time.perf_counter()
        predict_action(frame, p.policy, torch.device("cpu"), p.pre, p.post, False, task="put the cup in the basket",
                       robot_type="omniact")
        return 1000 * (time.perf_counter() - t0)

    call()  # warm-up
    model = []
    for _ in range(n):
        p.policy.reset()
        model.append(call())
    p.policy.reset()
    ticks = [call() for _ in range(n)]
    obs_ms = []
    for _ in range(20):
        t0 = time.perf_counter()
        observe(p.layout, arm, gripper, cams)
        obs_ms.append(1000 * (time.perf_counter() - t0))
    for d in (arm, gripper, *cams.values()):
        d.shutdown()
    world.close()
    q = lambda xs, f: round(sorted(xs)[int(f * (len(xs) - 1))], 2)  # noqa: E731
    return {"model_forward_ms": {"median": q(model, 0.5), "p90": q(model, 0.9)},
            "per_tick_ms": {"mean": round(statistics.fmean(ticks), 2), "median": q(ticks, 0.5)},
            "hal_observation_ms": {"median": q(obs_ms, 0.5)}, "n": n, "threads": 1}


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="benchmarks/results/lerobot_eval.json")
    ap.add_argument("--checkpoint", default="act_cup_basket_features")
    ap.add_argument("--seeds", type=int, default=20, help="seeds 2000.. (each run clean and perturbed)")
    ap.add_argument("--target", default="basket", help="where the cup goes (the checkpoint's task)")
    ap.add_argument("--max-seconds", type=float, default=20.0)
    ap.add_argument("--executors", default="expert,policy")
    ap.add_argument("--timing-only", action="store_true", help="only (re)measure inference time into --out")
    args = ap.parse_args(argv)
    if args.timing_only:
        report = json.loads(Path(args.out).read_text()) if Path(args.out).is_file() else {}
        report["inference"] = time_inference(args.checkpoint)
        Path(args.out).write_text(json.dumps(report, indent=1))
        print(json.dumps(report["inference"], indent=1))
        return 0
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for ex in args.executors.split(","):
        for i in range(args.seeds):
            for pert in (None, PERTURBATIONS[i % len(PERTURBATIONS)]):
                row = run_one(ex, 2000 + i, pert, args.checkpoint, args.max_seconds, args.target)
                rows.append(row)
                print(json.dumps({k: row[k] for k in ("executor", "seed", "perturbation", "code", "success",
                                                      "final_location", "monitor_achieved", "wall_s")}),
                      file=sys.stderr, flush=True)
    report = {"what": "pick_and_place of the cup into the basket, learned ACT policy vs scripted expert, MuJoCo "
                      "tabletop, seeds 2000.. (training used 1000-1059); monitor = FastMonitor.verify post-check",
              "checkpoint": args.checkpoint, "policy_inputs": policy_inputs(args.checkpoint),
              "seeds": args.seeds, "perturbations": PERTURBATIONS,
              "summary": summarise(rows), "wall_s": round(time.perf_counter() - t0, 1),
              "inference": time_inference(args.checkpoint),
              "cpu": "2 shared cores, torch 1 thread, other jobs running", "runs": rows}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    print(json.dumps(report["summary"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
