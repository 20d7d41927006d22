"""Simulator benchmark: frame render time per camera, simulated seconds per
wall second, and the wall time of one pick-and-place and one navigation.

    MUJOCO_GL=egl python benchmarks/sim.py [--quick] [--out benchmarks/results]

Prints a table and writes ``sim.json`` and ``sim.csv`` under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import statistics
import sys
import time
from typing import Any


def _median_ms(samples: list[float]) -> float:
    return round(1000 * statistics.median(samples), 2)


def bench_render(world: Any, cameras: list[str], n: int, size: tuple[int, int]) -> list[dict[str, Any]]:
    rows = []
    for cam in cameras:
        world.render(cam, *size)  # warm-up: context and buffers
        times = []
        for _ in range(n):
            world.run_for(0.02)  # a new state each frame, as when a skill is running
            t = time.perf_counter()
            world.render(cam, *size)
            times.append(time.perf_counter() - t)
        rows.append({"scene": world.kind, "camera": cam, "width": size[0], "height": size[1], "frames": n,
                     "median_ms": _median_ms(times), "p90_ms": round(1000 * sorted(times)[int(0.9 * (n - 1))], 2)})
    return rows


def bench_pick(trials: int) -> dict[str, Any]:
    from omniact_sim_mujoco.episodes import run_pick_episode
    from omniact_sim_mujoco.world import SimWorld

    jobs = [("pillbox", "tray", "basket"), ("bowl_1", "table", "basket"), ("bottle", "tray", "basket"),
            ("cup", "table", "tray"), ("book", "table", "tray"), ("sponge", "tray", "table")]
    walls, sims, ok = [], [], 0
    for i in range(trials):
        item, src, dst = jobs[i % len(jobs)]
        with SimWorld.tabletop(i // len(jobs)) as world:
            ep = run_pick_episode(world, item, src, dst, capture_phases=False, cameras=())
        walls.append(ep.wall_s)
        sims.append(ep.sim_s)
        ok += int(ep.result.ok and ep.oracle.location(item) == dst)
    return {"skill": "pick_and_place", "trials": trials, "success": ok,
            "median_wall_s": round(statistics.median(walls), 3), "median_sim_s": round(statistics.median(sims), 2),
            "sim_per_wall": round(sum(sims) / sum(walls), 1)}


def bench_nav(trials: int) -> dict[str, Any]:
    from omniact_sim_mujoco.episodes import run_navigation_episode
    from omniact_sim_mujoco.world import SimWorld

    places = ["entrance", "kitchen", "manipulation_station", "sofa", "corner_area"]
    walls, sims, ok = [], [], 0
    for i in range(trials):
        with SimWorld.home(i) as world:
            ep = run_navigation_episode(world, places[i % len(places)], capture_phases=False, cameras=())
        walls.append(ep.wall_s)
        sims.append(ep.sim_s)
        ok += int(ep.result.ok and ep.oracle.base.place == places[i % len(places)])
    return {"skill": "navigate_to", "trials": trials, "success": ok,
            "median_wall_s": round(statistics.median(walls), 3), "median_sim_s": round(statistics.median(sims), 2),
            "sim_per_wall": round(sum(sims) / sum(walls), 1)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="MuJoCo sim benchmark (render, pick-and-place, navigation)")
    parser.add_argument("--quick", action="store_true", help="a small run for CI smoke")
    parser.add_argument("--out", default=os.path.join("benchmarks", "results"))
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco

        from omniact_sim_mujoco.world import SimWorld
    except ImportError as exc:
        print(f"needs the sim plugin: pip install -e plugins/sim_mujoco ({exc})", file=sys.stderr)
        return 2
    frames, picks, navs = (10, 3, 3) if args.quick else (60, 18, 10)
    size = (args.width, args.height)

    t0 = time.perf_counter()
    with SimWorld.tabletop(0) as table:
        render_rows = bench_render(table, ["front", "side", "wrist"], frames, size)
    with SimWorld.home(0) as home:
        render_rows += bench_render(home, ["overview", "living_room_cam", "base_camera"], frames, size)
    skill_rows = [bench_pick(picks), bench_nav(navs)]

    print(f"\nframe render time ({size[0]}x{size[1]}, MUJOCO_GL={os.environ['MUJOCO_GL']}, shadows off)")
    print(f"{'scene':10} {'camera':16} {'median ms':>10} {'p90 ms':>8}")
    for r in render_rows:
        print(f"{r['scene']:10} {r['camera']:16} {r['median_ms']:>10.2f} {r['p90_ms']:>8.2f}")
    print(f"\n{'skill':16} {'trials':>6} {'ok':>4} {'median wall s':>14} {'median sim s':>13} {'sim s / wall s':>15}")
    for r in skill_rows:
        print(f"{r['skill']:16} {r['trials']:>6} {r['success']:>4} {r['median_wall_s']:>14.3f} "
              f"{r['median_sim_s']:>13.2f} {r['sim_per_wall']:>15.1f}")

    os.makedirs(args.out, exist_ok=True)
    report = {"benchmark": "sim", "quick": args.quick, "mujoco": mujoco.__version__,
              "machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                          "python": platform.python_version()},
              "render": render_rows, "skills": skill_rows, "total_wall_s": round(time.perf_counter() - t0, 1)}
    with open(os.path.join(args.out, "sim.json"), "w") as f:
        json.dump(report, f, indent=2)
    with open(os.path.join(args.out, "sim.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["kind", "scene_or_skill", "camera", "metric", "value"])
        for r in render_rows:
            w.writerow(["render", r["scene"], r["camera"], "median_ms", r["median_ms"]])
        for r in skill_rows:
            for k in ("median_wall_s", "median_sim_s", "sim_per_wall", "success", "trials"):
                w.writerow(["skill", r["skill"], "", k, r[k]])
    print(f"\nwrote {args.out}/sim.json and sim.csv")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
