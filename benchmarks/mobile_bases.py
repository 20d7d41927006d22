"""Mobile-base drivers on loopback: Keenon bridge load and Nav2 round trips.

    python benchmarks/mobile_bases.py [--quick] [--out benchmarks/results/mobile_bases.json]

Keenon: one goal over the reference bridge (protocol v2) with a point robot
that reports a new goal 50 ms late; HTTP requests and TCP connections per goal
and per second, and whether the result belongs to the goal.
Nav2: the driver through roslibpy against the loopback rosbridge server over
the MuJoCo home base; goal sent -> first feedback, cancel -> CANCELED result,
a full NavigateToPose goal, and call_service round trips (median, p90).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import threading
import time
from pathlib import Path
from typing import Any, Optional

os.environ.setdefault("MUJOCO_GL", "egl")


def keenon(goals: int) -> dict[str, Any]:
    from omniact_keenon.base import KeenonBase, KeenonConfig
    from omniact_keenon.reference_bridge import BridgeServer, GoalRequest, RobotAdapter, RobotSnapshot
    from omniact_sdk.hal import Pose2D

    places = {"dock": (0.0, 0.0), "a": (3.0, 1.0), "b": (-2.0, 2.5)}

    class Robot(RobotAdapter):  # straight lines at 2.3 m/s, new goals reported 50 ms late
        def __init__(self) -> None:
            self.x = self.y = 0.0
            self.goal: Optional[GoalRequest] = None
            self.reported: Optional[str] = None
            self.state, self.t0, self.t = "accepted", 0.0, time.monotonic()
            self.lock = threading.Lock()

        def places(self):
            return {n: (x, y, 0.0) for n, (x, y) in places.items()}

        def speed_range(self):
            return (0.1, 3.0)

        def start(self, goal):
            with self.lock:
                self.goal, self.t0 = goal, time.monotonic()

        def cancel(self, goal_id):
            return False

        def snapshot(self):
            with self.lock:
                now = time.monotonic()
                dt, self.t = now - self.t, now
                g = self.goal
                if g is not None and self.reported != g.id and now - self.t0 >= 0.05:
                    self.reported, self.state = g.id, "moving"
                if g is not None and self.reported == g.id and self.state == "moving":
                    gx, gy = places[g.place]
                    d, step = math.hypot(gx - self.x, gy - self.y), 2.3 * dt
                    if step >= d:
                        self.x, self.y, self.state = gx, gy, "arrived"
                    else:
                        self.x, self.y = self.x + (gx - self.x) * step / d, self.y + (gy - self.y) * step / d
                return RobotSnapshot(x=self.x, y=self.y, theta=0.0, goal_id=self.reported, goal_state=self.state)

    server = BridgeServer(Robot()).start()
    rows = []
    try:
        cfg = KeenonConfig(bridge_url=server.url, max_speed=2.3,
                           locations={n: Pose2D(x=x, y=y) for n, (x, y) in places.items()})
        with KeenonBase(cfg) as base:
            for i in range(goals):
                place = "a" if i % 2 == 0 else "b"
                r0, c0, t0 = server.requests, server.connections, time.monotonic()
                st = base.go_to(place, timeout=30)
                wall = time.monotonic() - t0
                rows.append({"place": place, "wall_s": round(wall, 3), "requests": server.requests - r0,
                             "new_connections": server.connections - c0, "right_goal": st.location == place})
    finally:
        server.close()
    wall = sum(r["wall_s"] for r in rows)
    return {"goals": rows, "requests_per_s": round(sum(r["requests"] for r in rows) / wall, 1),
            "connections_total": server.connections, "all_results_for_their_goal": all(r["right_goal"] for r in rows)}


def nav2(calls: int) -> dict[str, Any]:
    import roslibpy

    from omniact_nav2.base import Nav2Base, Nav2Config
    from omniact_nav2.loopback import RosbridgeServer
    from omniact_sim_mujoco.drivers import SimBase
    from omniact_sim_mujoco.world import SimWorld

    world = SimWorld.home(0, realtime_factor=5.0)
    robot = SimBase(world=world, name="robot")
    robot.configure()
    robot.activate()
    server = RosbridgeServer(robot).start()
    out: dict[str, Any] = {}
    try:
        places = {n: p.model_dump() for n, p in robot.config.locations.items()}
        with Nav2Base(Nav2Config(url=server.url, locations=places), name="nav2") as base:
            t0 = time.monotonic()
            base.go_to("kitchen", wait=False)
            while base.status().distance_remaining is None:
                time.sleep(0.001)
            out["goal_to_first_feedback_ms"] = round(1000 * (time.monotonic() - t0), 1)
            t0 = time.monotonic()
            base.cancel()
            st = base.wait(timeout=10)
            out["cancel_to_result_ms"] = round(1000 * (time.monotonic() - t0), 1)
            out["cancel_status"] = st.status.value
            t0 = time.monotonic()
            st = base.go_to("entrance", timeout=120)
            out["full_goal_s"] = round(time.monotonic() - t0, 2)
            out["full_goal_status"] = st.status.value
        ros = roslibpy.Ros(server.url, transport="asyncio")
        ros.run(timeout=5)
        srv = roslibpy.Service(ros, "/navigate_to_pose/_action/cancel_goal", "action_msgs/srv/CancelGoal")
        req = roslibpy.ServiceRequest({"goal_info": {"goal_id": {"uuid": [0] * 16}, "stamp": {"sec": 0, "nanosec": 0}}})
        lat = []
        for _ in range(calls):
            t0 = time.perf_counter()
            srv.call(req, timeout=5)
            lat.append(1000 * (time.perf_counter() - t0))
        ros.close()
        lat.sort()
        out["call_service_ms"] = {"n": calls, "median": round(statistics.median(lat), 2),
                                  "p90": round(lat[int(0.9 * (len(lat) - 1))], 2)}
    finally:
        server.close()
        robot.shutdown()
        world.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="benchmarks/results/mobile_bases.json")
    ns = ap.parse_args()
    result = {"keenon": keenon(2 if ns.quick else 6), "nav2": nav2(20 if ns.quick else 200)}
    k, n = result["keenon"], result["nav2"]
    print(f"keenon: {k['requests_per_s']} requests/s over {k['connections_total']} connection(s); "
          f"results for their goal: {k['all_results_for_their_goal']}")
    print(f"nav2: goal -> first feedback {n['goal_to_first_feedback_ms']} ms, cancel -> result "
          f"{n['cancel_to_result_ms']} ms ({n['cancel_status']}), full goal {n['full_goal_s']} s "
          f"({n['full_goal_status']}), call_service median {n['call_service_ms']['median']} ms "
          f"p90 {n['call_service_ms']['p90']} ms")
    Path(ns.out).parent.mkdir(parents=True, exist_ok=True)
    Path(ns.out).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
