"""A loopback rosbridge v2 server that plays Nav2 over any HAL ``MobileBase``
(the MuJoCo home base in the tests), so the driver and an unmodified roslibpy
can be exercised with no ROS install.

Operations served, as ROSBRIDGE_PROTOCOL.md specifies them: ``advertise``,
``unadvertise``, ``publish``, ``subscribe``, ``unsubscribe``, ``call_service``
(-> ``service_response``), ``send_action_goal`` (-> ``action_feedback``,
``action_result``), ``cancel_action_goal``. What it plays: the
``NavigateToPose`` action (a goal pose must be a named place of the base),
``<action>/_action/cancel_goal``, ``/amcl_pose`` and ``/battery_state``, and
preemption the way Nav2's action server does it (the older goal is aborted
with no error). Faults to inject: :attr:`reject_goals`, :attr:`abort_after`,
:attr:`battery`, :attr:`position_std`, :attr:`frozen` (a link that stalls
without closing), and :meth:`close` mid-goal.

    python -m omniact_nav2.loopback --port 9090     # over the MuJoCo home base
"""

from __future__ import annotations

import asyncio
import json
import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Optional

from omniact_sdk.errors import MissingExtraError
from omniact_sdk.hal import MobileBase, NavStatus, Pose2D

from . import messages as m

log = logging.getLogger("omniact.nav2.loopback")

__all__ = ["RosbridgeServer"]


@dataclass
class _ServerGoal:
    id: str
    conn: Any
    place: str
    pose: Pose2D
    started: float = field(default_factory=time.monotonic)
    cancel: bool = False
    preempted: bool = False


class RosbridgeServer:
    """rosbridge v2 on ``ws://host:port`` (``port=0``: a free one, see :attr:`url`)."""

    def __init__(self, base: MobileBase, *, host: str = "127.0.0.1", port: int = 0,
                 action: str = "/navigate_to_pose", frame_id: str = "map", amcl_topic: str = "/amcl_pose",
                 battery_topic: str = "/battery_state", rate: float = 10.0) -> None:
        self.base = base
        self.host, self.port = host, port
        self.action, self.frame_id = action, frame_id
        self.amcl_topic, self.battery_topic = amcl_topic, battery_topic
        self.period = 1.0 / rate
        # faults and readings a test may set
        self.reject_goals = False
        self.abort_after: Optional[float] = None  # s into a goal, abort it with an error code
        self.battery = 0.8
        self.position_std: Optional[float] = 0.05  # None: AMCL publishes nothing
        self.frozen = False  # a stalled link: nothing is sent, nothing received is acted on
        # what came in, for tests
        self.ops: list[dict[str, Any]] = []
        self.published: dict[str, list[Any]] = {}
        self.advertised: dict[str, str] = {}
        self.cancel_all_calls = 0
        self._subs: dict[Any, set[str]] = {}
        self._goal: Optional[_ServerGoal] = None
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._server: Any = None
        self._thread: Optional[threading.Thread] = None
        self._ready = threading.Event()

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    # -- lifecycle -------------------------------------------------------------------------------
    def start(self) -> "RosbridgeServer":
        try:
            import websockets  # noqa: F401
        except ImportError:
            raise MissingExtraError("websockets", "omniact-nav2", "loopback") from None
        self._ready.clear()
        self._thread = threading.Thread(target=self._run, name="rosbridge-loopback", daemon=True)
        self._thread.start()
        if not self._ready.wait(10):
            raise RuntimeError("loopback rosbridge server did not start")
        return self

    def close(self) -> None:
        """Stop listening and drop every connection (a rosbridge that dies). The
        base is not stopped: a robot whose bridge died drives on."""
        loop = self._loop
        if loop is None:
            return
        fut = asyncio.run_coroutine_threadsafe(self._shutdown(), loop)
        try:
            fut.result(timeout=10)
        finally:
            loop.call_soon_threadsafe(loop.stop)
            if self._thread is not None:
                self._thread.join(timeout=10)
            self._loop = None

    def __enter__(self) -> "RosbridgeServer":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop
        asyncio.set_event_loop(loop)
        loop.run_until_complete(self._serve())
        loop.run_forever()
        loop.run_until_complete(loop.shutdown_asyncgens())
        loop.close()

    async def _serve(self) -> None:
        from websockets.asyncio.server import serve

        self._server = await serve(self._connection, self.host, self.port, compression=None)
        self.port = self._server.sockets[0].getsockname()[1]
        self._tasks = [asyncio.ensure_future(self._publish_loop())]
        self._ready.set()

    async def _shutdown(self) -> None:
        for t in self._tasks:
            t.cancel()
        self._server.close()
        await self._server.wait_closed()
        self._goal = None

    # -- one client -------------------------------------------------------------------------------
    async def _connection(self, ws: Any) -> None:
        self._subs[ws] = set()
        try:
            async for raw in ws:
                try:
                    msg = json.loads(raw)
                except ValueError:
                    await self._status(ws, "error", "message is not JSON")
                    continue
                if self.frozen:
                    continue
                self.ops.append(msg)
                await self._dispatch(ws, msg)
        except Exception as exc:  # noqa: BLE001 - a dropped client ends its handler only
            log.debug("loopback: connection ended: %s", exc)
        finally:
            self._subs.pop(ws, None)

    async def _dispatch(self, ws: Any, msg: dict[str, Any]) -> None:
        op = msg.get("op")
        if op == "advertise":
            self.advertised[msg["topic"]] = msg.get("type", "")
        elif op == "unadvertise":
            self.advertised.pop(msg.get("topic", ""), None)
        elif op == "publish":
            self.published.setdefault(msg["topic"], []).append(msg.get("msg"))
            if msg["topic"] == "/initialpose":
                self.position_std = 0.05  # AMCL takes the initial pose
        elif op == "subscribe":
            self._subs[ws].add(msg["topic"])
            await self._publish_to(ws, msg["topic"])
        elif op == "unsubscribe":
            self._subs[ws].discard(msg.get("topic", ""))
        elif op == "call_service":
            await self._call_service(ws, msg)
        elif op == "send_action_goal":
            await self._send_goal(ws, msg)
        elif op == "cancel_action_goal":
            g = self._goal
            if g is not None and g.id == msg.get("id") and g.conn is ws:
                g.cancel = True
                await asyncio.to_thread(self.base.cancel)
        else:
            await self._status(ws, "error", f"unknown op {op!r}")

    async def _status(self, ws: Any, level: str, text: str) -> None:
        await ws.send(json.dumps({"op": "status", "level": level, "msg": text}))

    async def _call_service(self, ws: Any, msg: dict[str, Any]) -> None:
        out: dict[str, Any] = {"op": "service_response", "service": msg.get("service")}
        if "id" in msg:
            out["id"] = msg["id"]
        if msg.get("service") == f"{self.action}/_action/cancel_goal":
            self.cancel_all_calls += 1
            g = self._goal
            if g is not None:
                g.cancel = True
            await asyncio.to_thread(self.base.cancel)  # also a goal from before a restart
            out.update(values={"return_code": 0, "goals_canceling": []}, result=True)
        else:
            out.update(values=f"Service {msg.get('service')} does not exist", result=False)
        await ws.send(json.dumps(out))

    # -- NavigateToPose ---------------------------------------------------------------------------
    def _place_of(self, pose_stamped: dict[str, Any]) -> Optional[tuple[str, Pose2D]]:
        if (pose_stamped.get("header") or {}).get("frame_id", self.frame_id) != self.frame_id:
            return None
        want = m.pose_from_msg(pose_stamped.get("pose") or {})
        for name, p in self.base.config.locations.items():
            if p.distance_to(want) < 0.05:
                return name, p
        return None

    async def _result(self, ws: Any, gid: str, status: int, values: Any, result: bool = True) -> None:
        await ws.send(json.dumps({"op": "action_result", "id": gid, "action": self.action,
                                  "values": values, "status": status, "result": result}))

    async def _send_goal(self, ws: Any, msg: dict[str, Any]) -> None:
        gid = msg.get("id", "")
        if msg.get("action") != self.action or msg.get("action_type") != m.NAVIGATE_TO_POSE:
            return await self._result(ws, gid, m.STATUS_UNKNOWN, f"no action server {msg.get('action')} of type "
                                                                 f"{msg.get('action_type')}", result=False)
        args = msg.get("args") or {}
        found = self._place_of(args.get("pose") or {}) if isinstance(args, dict) else None
        if self.reject_goals or found is None:
            # what rosbridge sends when the action server rejects a goal
            return await self._result(ws, gid, m.STATUS_UNKNOWN, "Action goal was rejected", result=False)
        old = self._goal
        if old is not None:
            old.preempted = True  # Nav2 aborts the goal a newer one replaces
        goal = _ServerGoal(id=gid, conn=ws, place=found[0], pose=found[1])
        self._goal = goal
        await asyncio.to_thread(self.base.go_to, goal.place, wait=False)
        asyncio.ensure_future(self._drive(ws, goal, feedback=bool(msg.get("feedback"))))

    async def _drive(self, ws: Any, goal: _ServerGoal, feedback: bool) -> None:
        try:
            while True:
                await asyncio.sleep(self.period)
                if self.frozen:
                    continue
                if goal.preempted:
                    return await self._result(ws, goal.id, m.STATUS_ABORTED, {"error_code": 0, "error_msg": ""})
                st = await asyncio.to_thread(self.base.status)
                if feedback:
                    await ws.send(json.dumps({"op": "action_feedback", "id": goal.id, "action": self.action,
                                              "values": self._feedback(goal, st.pose)}))
                if self.abort_after is not None and time.monotonic() - goal.started > self.abort_after:
                    await asyncio.to_thread(self.base.cancel)
                    self._end(goal)
                    return await self._result(ws, goal.id, m.STATUS_ABORTED,
                                              {"error_code": 9000, "error_msg": "injected: controller failed"})
                if not st.status.done:
                    continue
                self._end(goal)
                if st.status is NavStatus.ARRIVED:
                    return await self._result(ws, goal.id, m.STATUS_SUCCEEDED, {"error_code": 0, "error_msg": ""})
                if st.status is NavStatus.CANCELLED and goal.cancel:
                    return await self._result(ws, goal.id, m.STATUS_CANCELED, {"error_code": 0, "error_msg": ""})
                return await self._result(ws, goal.id, m.STATUS_ABORTED,
                                          {"error_code": 9000, "error_msg": st.message or st.status.value})
        except Exception as exc:  # noqa: BLE001 - the client went away mid-goal
            log.debug("loopback: goal %s ended with the connection: %s", goal.id, exc)

    def _end(self, goal: _ServerGoal) -> None:
        if self._goal is goal:
            self._goal = None

    def _feedback(self, goal: _ServerGoal, pose: Pose2D) -> dict[str, Any]:
        t = time.monotonic() - goal.started
        dist = pose.distance_to(goal.pose)
        speed = max(self.base.config.max_speed, 1e-3)
        return {"current_pose": m.pose_stamped(pose, self.frame_id),
                "navigation_time": {"sec": int(t), "nanosec": int((t % 1) * 1e9)},
                "estimated_time_remaining": {"sec": int(dist / speed), "nanosec": 0},
                "number_of_recoveries": 0, "distance_remaining": dist}

    # -- topics --------------------------------------------------------------------------------------
    async def _publish_loop(self) -> None:
        n = 0
        while True:
            await asyncio.sleep(self.period * 2)
            if self.frozen:
                continue
            n += 1
            for ws, topics in list(self._subs.items()):
                for topic in list(topics):
                    if topic == self.battery_topic and n % 5:
                        continue  # battery at a fifth of the AMCL rate
                    try:
                        await self._publish_to(ws, topic)
                    except Exception:  # noqa: BLE001 - closed connection; its handler cleans up
                        pass

    async def _publish_to(self, ws: Any, topic: str) -> None:
        msg: Any = None
        if topic == self.amcl_topic and self.position_std is not None:
            st = await asyncio.to_thread(self.base.status)
            msg = m.pose_with_covariance(st.pose, self.frame_id, std_xy=self.position_std)
        elif topic == self.battery_topic:
            msg = {"header": m.header(""), "percentage": self.battery, "voltage": 25.0,
                   "power_supply_status": 2, "present": True}
        if msg is not None:
            await ws.send(json.dumps({"op": "publish", "topic": topic, "msg": msg}))


def main(argv: Optional[list[str]] = None) -> None:
    """Serve the MuJoCo home base over rosbridge on loopback until Ctrl-C."""
    import argparse
    import signal

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=9090)
    ap.add_argument("--realtime-factor", type=float, default=1.0)
    ns = ap.parse_args(argv)
    from omniact_sim_mujoco.drivers import SimBase, SimBaseConfig
    from omniact_sim_mujoco.world import SimWorld

    world = SimWorld.home(0, realtime_factor=ns.realtime_factor)
    base = SimBase(SimBaseConfig(), world=world, name="sim-nav2")
    base.configure()
    base.activate()
    server = RosbridgeServer(base, host=ns.host, port=ns.port).start()

    def _stop(*_: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _stop)  # `kill PID` shuts down as cleanly as Ctrl-C
    print(f"rosbridge v2 loopback over the MuJoCo home base on {server.url} (Ctrl-C stops)")
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
        base.shutdown()
        world.close()


if __name__ == "__main__":
    main()
