"""The UR controller emulator (``omniact-ursim``) driven by the real ur_rtde
client: the emulator's RTDE loop rate and jitter (as its own loop measures it,
and as a ur_rtde receiver sees the data stream), the verified round trip of a
moveJ through ``UR5eArm`` (command sent -> RTDE shows the target reached), and
the stop latency (``stop()`` called mid-move -> RTDE shows every joint still).

    python benchmarks/ursim.py [--quick] [--out benchmarks/results]

Without ``--quick`` it also times the fast visual monitor halting pick_and_place
on the MuJoCo desk (``--world tabletop``): onset -> anomaly -> arm still over RTDE.

Prints a table and writes ``ursim.json``. Numbers are for this machine, with
the emulator in kinematic mode; a real UR5e's controller runs its loop in
hard real time and decelerates by its own dynamics.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import threading
import time
from pathlib import Path
from typing import Any


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    k = (len(ordered) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def _row(values: list[float]) -> dict[str, float]:
    return {"n": len(values), "p50": _pct(values, 0.5), "p95": _pct(values, 0.95), "max": max(values),
            "mean": statistics.fmean(values)}


def stream_rate(host: str, seconds: float) -> dict[str, Any]:
    import rtde_receive

    r = rtde_receive.RTDEReceiveInterface(host, 500.0)
    try:
        stamps: list[float] = []
        last = None
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ts = r.getTimestamp()
            if ts != last:
                stamps.append(ts)
                last = ts
            time.sleep(0.0002)
    finally:
        r.disconnect()
    gaps = [(b - a) * 1e3 for a, b in zip(stamps, stamps[1:])]
    return {"packages_seen_per_s": len(stamps) / seconds, "gap_ms": _row(gaps)}


def move_round_trip(arm: Any, n: int) -> dict[str, Any]:
    """Verified: command -> RTDE shows the target; the motion itself is 2*sqrt(d/a)."""
    home = list(arm.get_state().joints)
    times: list[float] = []
    handshake: list[float] = []
    for i in range(n):
        target = list(home)
        target[0] += 0.05 if i % 2 == 0 else 0.0
        t0 = time.perf_counter()
        arm.move_joints(target, speed=1.0, wait=False)  # the register handshake only
        handshake.append((time.perf_counter() - t0) * 1e3)
        arm.wait_until_stopped(5.0)
        time.sleep(0.05)
    for i in range(n):
        target = list(home)
        target[0] += 0.05 if i % 2 == 0 else 0.0
        t0 = time.perf_counter()
        arm.move_joints(target, speed=1.0)
        got = arm.get_state().joints
        dt = (time.perf_counter() - t0) * 1e3
        if max(abs(a - b) for a, b in zip(got, target)) < 0.01:
            times.append(dt)
    profile_ms = 2 * (0.05 / arm.config.joint_acceleration) ** 0.5 * 1e3
    return {"verified": _row(times), "handshake": _row(handshake), "motion_profile_ms": profile_ms}


def stop_latency(arm: Any, sim: Any, n: int) -> dict[str, Any]:
    base = list(arm.get_state().joints)
    lat: list[float] = []
    coast: list[float] = []
    for i in range(n):
        far = list(base)
        far[0] = base[0] + (1.5 if i % 2 == 0 else -1.5)
        t = threading.Thread(target=lambda: arm.move_joints(far, speed=1.0), daemon=True)
        t.start()
        end = time.monotonic() + 5
        while max(abs(v) for v in arm._receive.getActualQd()) < 0.95 and time.monotonic() < end:
            time.sleep(0.001)
        q0 = arm.get_state().joints
        t0 = time.perf_counter()
        arm.stop()  # what a monitor's preemption calls
        while any(abs(v) > 1e-3 for v in arm._receive.getActualQd()):  # read back over RTDE
            time.sleep(0.0005)
        lat.append((time.perf_counter() - t0) * 1e3)
        coast.append(max(abs(a - b) for a, b in zip(arm.get_state().joints, q0)))
        t.join(5)
        arm.move_joints(base, speed=1.0)
    return {"onset_to_stopped_ms": _row(lat), "coast_rad": _row(coast),
            "deceleration": arm.config.stop_deceleration}


def monitor_halt(n: int) -> dict[str, Any]:
    """The fast visual monitor halts pick_and_place mid-approach on the MuJoCo desk:
    onset (the cup pushed aside in the cameras' view) -> anomaly -> every joint still over RTDE."""
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    import rtde_receive
    from omniact_sim_mujoco.calibration import scene_calibration
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.engine import Executor
    from omniact_sdk.monitors.fast import FastMonitor
    from omniact_sdk.physical import PickAndPlace, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.plugins import PluginHost
    from omniact_sdk.skills import SkillRegistry
    from omniact_ur5e.ursim.launch import start_ursim
    from omniact_ur5e.ursim.mujoco_world import COLORS, desk_calibration, desk_devices

    detected, stopped, preempted = [], [], 0
    book = StrategyBook.from_host(PluginHost(autoload=False, only=[], builtins=True, environ={}))
    for _ in range(n):
        with start_ursim(args=["--world", "tabletop", "--activation-time", "0.1"]) as sim:
            world = SimWorld.tabletop(0)
            devices = desk_devices(sim, world)
            watch = rtde_receive.RTDEReceiveInterface(sim.host)
            try:
                for dev in devices.values():
                    dev.configure()
                    dev.activate()
                reg = SkillRegistry()
                reg.register(PickAndPlace())
                step = reg.validate_step({"next_step": {"action": "pick_and_place", "parameters": {
                    "item_name": "cup", "source": "table", "target": "basket"}}})
                marks: dict[str, float] = {}

                def push() -> None:
                    end = time.monotonic() + 10
                    while max(abs(v) for v in watch.getActualQd()) < 0.05 and time.monotonic() < end:
                        time.sleep(0.005)
                    time.sleep(0.2)
                    pos, _ = world.object_pose("cup")
                    world.set_object_pose("cup", (pos[0] + 0.07, pos[1] + 0.07, pos[2] + 0.005))
                    marks["onset"] = time.monotonic()
                    while max(abs(v) for v in watch.getActualQd()) > 1e-3 and time.monotonic() < end:
                        time.sleep(0.0005)
                    marks["still"] = time.monotonic()

                t = threading.Thread(target=push, daemon=True)
                t.start()
                settings = {"skills": {"detector": "color", "detector_options": {"colors": COLORS, "tolerance": 50},
                                       "pick_and_place": "calibrated_grasp"},
                            "calibrated_grasp": desk_calibration(world)}
                with Executor(devices, monitor=FastMonitor(scene_calibration(world, fixed=("front", "side"),
                                                                             wrist=())),
                              settings=settings, resources={STRATEGY_BOOK: book}) as ex:
                    out = ex.execute(step).outcomes[0]
                t.join(15)
                if out.result.code.value == "PREEMPTED" and "still" in marks:
                    preempted += 1
                    detected.append((out.result.data["preemption"]["detected_wall"] - marks["onset"]) * 1e3)
                    stopped.append((marks["still"] - marks["onset"]) * 1e3)
            finally:
                watch.disconnect()
                for dev in devices.values():
                    dev.shutdown()
                world.close()
    return {"trials": n, "preempted": preempted, "onset_to_anomaly_ms": _row(detected) if detected else None,
            "onset_to_still_over_rtde_ms": _row(stopped) if stopped else None}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="benchmarks/results")
    args = ap.parse_args()
    from omniact_ur5e.arm import UR5eArm, UR5eConfig
    from omniact_ur5e.ursim.launch import start_ursim

    n = 5 if args.quick else 20
    out: dict[str, Any] = {"machine": platform.platform(), "python": sys.version.split()[0]}
    with start_ursim() as sim:
        out["stream"] = stream_rate(sim.host, 1.0 if args.quick else 3.0)
        arm = UR5eArm(UR5eConfig(host=sim.host, joint_acceleration=4.0,
                                 limits={"workspace": {"min": (-1, -1, -0.2), "max": (1, 1, 1.2)}}), name="ur5e")
        with arm:
            out["movej_verified_ms"] = move_round_trip(arm, n)
            out["stop"] = stop_latency(arm, sim, n)
        out["emulator_loop"] = sim.state()["loop"]
    if not args.quick:
        out["monitor_halt"] = monitor_halt(3)
    print(f"emulator loop   {out['emulator_loop']}")
    s = out["stream"]
    print(f"RTDE stream     {s['packages_seen_per_s']:.0f} packages/s seen by ur_rtde, gap p50 "
          f"{s['gap_ms']['p50']:.2f} ms p95 {s['gap_ms']['p95']:.2f} ms max {s['gap_ms']['max']:.2f} ms")
    m = out["movej_verified_ms"]
    print(f"moveJ 0.05 rad  verified round trip p50 {m['verified']['p50']:.1f} ms p95 {m['verified']['p95']:.1f} ms "
          f"(n={m['verified']['n']}; the motion profile alone is {m['motion_profile_ms']:.1f} ms); "
          f"command handshake p50 {m['handshake']['p50']:.2f} ms p95 {m['handshake']['p95']:.2f} ms")
    st = out["stop"]
    print(f"stop()          onset->stopped p50 {st['onset_to_stopped_ms']['p50']:.1f} ms p95 "
          f"{st['onset_to_stopped_ms']['p95']:.1f} ms, coast p50 {st['coast_rad']['p50']:.3f} rad "
          f"at {st['deceleration']} rad/s^2 from 1 rad/s")
    mh = out.get("monitor_halt")
    if mh and mh["onset_to_still_over_rtde_ms"]:
        print(f"visual monitor  {mh['preempted']}/{mh['trials']} preempted; onset->anomaly p50 "
              f"{mh['onset_to_anomaly_ms']['p50']:.0f} ms, onset->still over RTDE p50 "
              f"{mh['onset_to_still_over_rtde_ms']['p50']:.0f} ms (max {mh['onset_to_still_over_rtde_ms']['max']:.0f})")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    Path(args.out, "ursim.json").write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
