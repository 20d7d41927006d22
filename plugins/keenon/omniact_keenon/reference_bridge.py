"""A reference Keenon bridge: the HTTP side of bridge protocol v2, complete,
over a :class:`RobotAdapter` that a Keenon partner fills in with calls to the
vendor SDK (which only partners have, and which runs beside the robot).

    class MyKeenon(RobotAdapter):
        def places(self): ...             # PARTNER: read the robot's map points from the SDK
        def speed_range(self): ...         # PARTNER: the speed limits the SDK can set per task
        def start(self, goal): ...         # PARTNER: start a delivery/cruise task to goal.place at goal.max_speed
        def cancel(self, goal_id): ...     # PARTNER: stop the running task (None: any task)
        def snapshot(self): ...            # PARTNER: pose, mode, battery, localisation, the task's state

    BridgeServer(MyKeenon(), host="0.0.0.0", port=8090).serve_forever()

The server owns what the driver relies on: goal ids, one goal at a time,
refusals in the protocol's words, bodies that match ``bridge_v2.schema.json``,
HTTP/1.1 keep-alive. The adapter only says what the robot is doing and for
which goal id (map the vendor's task id to the goal id in ``start``).
The test suite runs this very server with a simulated adapter.
"""

from __future__ import annotations

import json
import socket
import threading
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Optional
from urllib.parse import unquote

from .bridge import PROTOCOL, PROTOCOL_PREFIX

__all__ = ["BridgeServer", "GoalRefused", "GoalRequest", "RobotAdapter", "RobotSnapshot"]

MODES = ("ready", "estop", "localization_lost", "charging")


@dataclass(frozen=True)
class GoalRequest:
    id: str
    place: str
    max_speed: float


class GoalRefused(Exception):
    """Raised by an adapter that cannot start a goal; ``reason`` is a protocol
    error word: busy, estop, localization_lost, charging, battery_low."""

    def __init__(self, reason: str, message: str = "") -> None:
        super().__init__(message or reason)
        self.reason = reason
        self.message = message or reason


@dataclass
class RobotSnapshot:
    """What the robot is doing now, in the protocol's terms (see the schema)."""

    x: float
    y: float
    theta: float
    mode: str = "ready"  # ready | estop | localization_lost | charging
    location: Optional[str] = None
    battery_percent: float = 100.0
    charging: bool = False
    localized: bool = True
    goal_id: Optional[str] = None  # the goal the state below belongs to
    goal_state: str = "accepted"  # accepted | moving | arrived | cancelled | blocked | failed
    goal_fault: Optional[str] = None  # estop | localization_lost | charging | battery_low
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


class RobotAdapter(ABC):
    """Where the partner's Keenon SDK calls go. Methods are called from the
    server's request threads, one at a time (the server holds a lock)."""

    @abstractmethod
    def places(self) -> dict[str, tuple[float, float, float]]:
        """The named points of the robot's map: name -> (x, y, theta) in m, m, rad."""

    @abstractmethod
    def speed_range(self) -> Optional[tuple[float, float]]:
        """(min, max) m/s the SDK can set as a task's speed limit; None if it cannot."""

    @abstractmethod
    def start(self, goal: GoalRequest) -> None:
        """Start driving to ``goal.place`` no faster than ``goal.max_speed``; return
        at once. Raise :class:`GoalRefused` when the robot cannot start."""

    @abstractmethod
    def cancel(self, goal_id: Optional[str]) -> bool:
        """Stop the task of ``goal_id`` (None: whatever task runs); True if one was running."""

    @abstractmethod
    def snapshot(self) -> RobotSnapshot:
        """The robot's state now."""

    def describe(self) -> str:
        return type(self).__name__


class BridgeServer:
    """Bridge protocol v2 over HTTP/1.1 for one adapter. ``port=0`` picks a free
    port (see :attr:`url`). Counts requests and connections for benchmarks."""

    def __init__(self, adapter: RobotAdapter, host: str = "127.0.0.1", port: int = 0) -> None:
        self.adapter = adapter
        self.lock = threading.Lock()
        self.requests = 0
        self.connections = 0
        self.goals: list[GoalRequest] = []  # every goal accepted, in order
        self.cancels: list[str] = []
        self._current: Optional[GoalRequest] = None
        self._socks: set[socket.socket] = set()
        self.server = ThreadingHTTPServer((host, port), self._handler())
        self.server.daemon_threads = True
        self._thread: Optional[threading.Thread] = None

    @property
    def url(self) -> str:
        host, port = self.server.server_address[:2]
        return f"http://{host}:{port}"

    def start(self) -> "BridgeServer":
        self._thread = threading.Thread(target=self.server.serve_forever, name="keenon-bridge", daemon=True)
        self._thread.start()
        return self

    def serve_forever(self) -> None:
        self.server.serve_forever()

    def close(self) -> None:
        """Stop serving and drop the kept-alive connections too (as a dying bridge would)."""
        self.server.shutdown()
        self.server.server_close()
        with self.lock:
            socks, self._socks = list(self._socks), set()
        for s in socks:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        if self._thread is not None:
            self._thread.join(timeout=5)

    # -- the protocol ----------------------------------------------------------------
    def info(self) -> dict[str, Any]:
        rng = self.adapter.speed_range()
        return {"protocol": PROTOCOL, "robot": self.adapter.describe(),
                "max_speed": None if rng is None else {"min": rng[0], "max": rng[1]}}

    def places(self) -> dict[str, Any]:
        return {"places": {n: {"x": x, "y": y, "theta": t} for n, (x, y, t) in self.adapter.places().items()}}

    def status(self) -> dict[str, Any]:
        s = self.adapter.snapshot()
        goal = None
        if self._current is not None:
            ours = s.goal_id == self._current.id
            goal = {"id": self._current.id, "place": self._current.place, "max_speed": self._current.max_speed,
                    # until the robot reports this goal's task, the goal is only accepted
                    "state": s.goal_state if ours else "accepted",
                    "fault": s.goal_fault if ours else None, "message": s.message if ours else ""}
        return {"protocol": PROTOCOL, "mode": s.mode if s.mode in MODES else "ready", "goal": goal,
                "pose": {"x": s.x, "y": s.y, "theta": s.theta}, "location": s.location,
                "battery": {"percent": max(0.0, min(100.0, s.battery_percent)), "charging": s.charging},
                "localized": s.localized, "message": s.message}

    def new_goal(self, body: Any) -> tuple[int, dict[str, Any]]:
        if not isinstance(body, dict) or set(body) != {"id", "place", "max_speed"} or not body.get("id") \
                or not isinstance(body.get("max_speed"), (int, float)) or body["max_speed"] <= 0:
            return 400, _error("bad_request", "body must be {id, place, max_speed > 0}")
        goal = GoalRequest(id=str(body["id"])[:64], place=str(body["place"]), max_speed=float(body["max_speed"]))
        if goal.place not in self.adapter.places():
            return 404, _error("unknown_place", f"no place {goal.place!r} on the robot's map")
        rng = self.adapter.speed_range()
        if rng is None or not rng[0] <= goal.max_speed <= rng[1]:
            return 422, _error("max_speed_unsupported", f"the robot cannot hold {goal.max_speed} m/s "
                                                       f"(it can: {rng})")
        s = self.adapter.snapshot()
        if self._current is not None and s.goal_id == self._current.id and s.goal_state in ("accepted", "moving"):
            return 409, _error("busy", f"goal {self._current.id} is running; cancel it first")
        if s.mode != "ready":
            return 409, _error(s.mode, f"robot is in mode {s.mode}")
        try:
            self.adapter.start(goal)
        except GoalRefused as exc:
            return 409, _error(exc.reason, exc.message)
        self._current = goal
        self.goals.append(goal)
        return 202, {"id": goal.id, "accepted": True}

    def cancel(self, goal_id: str) -> tuple[int, dict[str, Any]]:
        if not any(g.id == goal_id for g in self.goals):
            return 404, _error("unknown_goal", f"no goal {goal_id!r}")
        self.cancels.append(goal_id)
        running = self._current is not None and self._current.id == goal_id
        return 200, {"id": goal_id, "cancelled": bool(running and self.adapter.cancel(goal_id))}

    def stop(self) -> tuple[int, dict[str, Any]]:
        """Stop whatever runs, even a goal from before a bridge restart."""
        self.cancels.append("*")
        return 200, {"stopped": bool(self.adapter.cancel(None))}

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        bridge = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"  # keep-alive: one connection per driver

            def log_message(self, *args: Any) -> None:
                pass

            def setup(self) -> None:
                super().setup()
                with bridge.lock:
                    bridge.connections += 1
                    bridge._socks.add(self.connection)

            def finish(self) -> None:
                with bridge.lock:
                    bridge._socks.discard(self.connection)
                super().finish()

            def _send(self, code: int, body: dict[str, Any]) -> None:
                raw = json.dumps(body).encode()
                self.send_response(code)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(raw)))
                self.end_headers()
                self.wfile.write(raw)

            def _route(self, method: str) -> None:
                path = self.path.split("?", 1)[0]
                body: Any = None
                if method == "POST":
                    length = int(self.headers.get("Content-Length") or 0)
                    try:
                        body = json.loads(self.rfile.read(length) or b"{}")
                    except ValueError:
                        return self._send(400, _error("bad_request", "body is not JSON"))
                with bridge.lock:
                    bridge.requests += 1
                    if not path.startswith(PROTOCOL_PREFIX + "/"):
                        return self._send(404, _error("not_found", f"this bridge speaks {PROTOCOL_PREFIX}/"))
                    route = path[len(PROTOCOL_PREFIX):]
                    if method == "GET" and route == "/info":
                        return self._send(200, bridge.info())
                    if method == "GET" and route == "/places":
                        return self._send(200, bridge.places())
                    if method == "GET" and route == "/status":
                        return self._send(200, bridge.status())
                    if method == "POST" and route == "/stop":
                        return self._send(*bridge.stop())
                    if method == "POST" and route == "/goals":
                        return self._send(*bridge.new_goal(body))
                    parts = route.strip("/").split("/")
                    if method == "POST" and len(parts) == 3 and parts[0] == "goals" and parts[2] == "cancel":
                        return self._send(*bridge.cancel(unquote(parts[1])))
                self._send(404, _error("not_found", f"no route {method} {path}"))

            def do_GET(self) -> None:
                self._route("GET")

            def do_POST(self) -> None:
                self._route("POST")

        return Handler


def _error(word: str, message: str) -> dict[str, Any]:
    return {"error": word, "message": message}
