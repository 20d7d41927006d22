"""The Keenon stand-in: the package's reference bridge (real HTTP/1.1 on
loopback) over a simulated point robot that drives straight lines, reports a
new goal only ``accept_delay`` s after accepting it (as the trial's bridge
did), and can be put in e-stop, charging, low battery or lost localisation, or hang."""

from __future__ import annotations

import math
import threading
import time
from typing import Any, Callable, Iterator, Optional

import pytest

from omniact_keenon.reference_bridge import BridgeServer, GoalRefused, GoalRequest, RobotAdapter, RobotSnapshot

MAP = {"dock": (0.0, 0.0), "entrance": (3.0, 1.0), "living_room": (-2.0, 2.5), "kitchen": (1.0, -3.0)}


class FakeKeenon(RobotAdapter):
    def __init__(self, places: dict[str, tuple[float, float]], *, speed_scale: float = 8.0,
                 accept_delay: float = 0.0, speed_range: Optional[tuple[float, float]] = (0.1, 1.2)) -> None:
        self.map = {n: (x, y, 0.0) for n, (x, y) in places.items()}
        self.speed_scale = speed_scale
        self.accept_delay = accept_delay
        self.range = speed_range
        self.x = self.y = 0.0
        self.location: Optional[str] = "dock"
        self.mode = "ready"
        self.localized = True
        self.battery = 80.0
        self.charging = False
        self.goal: Optional[GoalRequest] = None
        self.goal_id: Optional[str] = None  # what the robot reports: lags self.goal by accept_delay
        self.goal_state = "accepted"
        self.goal_fault: Optional[str] = None
        self.started = 0.0
        self.estop_after: Optional[float] = None  # m driven before the e-stop is pressed
        self.driven = 0.0
        self.speeds: list[float] = []
        self.answering = threading.Event()  # cleared: the bridge hangs on its next status read
        self.answering.set()
        self.lock = threading.Lock()
        self._t = time.monotonic()

    def _tick(self) -> None:
        now = time.monotonic()
        dt, self._t = now - self._t, now
        if self.goal is None:
            return
        if self.goal_id != self.goal.id:
            if now - self.started < self.accept_delay:
                return
            self.goal_id, self.goal_state, self.goal_fault, self.location = self.goal.id, "moving", None, None
        if self.goal_state != "moving":
            return
        gx, gy, _ = self.map[self.goal.place]
        d = math.hypot(gx - self.x, gy - self.y)
        step = self.goal.max_speed * self.speed_scale * dt
        if self.estop_after is not None and self.driven + step >= self.estop_after:
            self.mode, self.goal_state, self.goal_fault = "estop", "failed", "estop"
            return
        if step >= d:
            self.x, self.y, self.goal_state, self.location = gx, gy, "arrived", self.goal.place
        else:
            self.x += (gx - self.x) * step / d
            self.y += (gy - self.y) * step / d
        self.driven += min(step, d)

    # -- RobotAdapter --------------------------------------------------------------
    def places(self) -> dict[str, tuple[float, float, float]]:
        return dict(self.map)

    def speed_range(self) -> Optional[tuple[float, float]]:
        return self.range

    def start(self, goal: GoalRequest) -> None:
        with self.lock:
            self._tick()
            if not self.localized:
                raise GoalRefused("localization_lost", "relocalize first")
            self.goal, self.started = goal, time.monotonic()
            self.speeds.append(goal.max_speed)

    def cancel(self, goal_id: Optional[str]) -> bool:
        with self.lock:
            self._tick()
            if self.goal is None or goal_id not in (None, self.goal.id):
                return False
            was = self.goal_state in ("accepted", "moving")
            if was:
                self.goal_id, self.goal_state = self.goal.id, "cancelled"
            return was

    def snapshot(self) -> RobotSnapshot:
        self.answering.wait(30)
        with self.lock:
            self._tick()
            return RobotSnapshot(x=self.x, y=self.y, theta=0.0, mode=self.mode, location=self.location,
                                 battery_percent=self.battery, charging=self.charging, localized=self.localized,
                                 goal_id=self.goal_id, goal_state=self.goal_state, goal_fault=self.goal_fault)


@pytest.fixture
def keenon_map() -> dict[str, tuple[float, float]]:
    """The robot's map: place -> (x, y)."""
    return dict(MAP)


@pytest.fixture
def make_robot(keenon_map: dict[str, tuple[float, float]]) -> Callable[..., FakeKeenon]:
    """``make_robot(speed_scale=8, accept_delay=0, speed_range=(0.1, 1.2))``: a simulated Keenon."""
    return lambda **kw: FakeKeenon(keenon_map, **kw)


@pytest.fixture
def make_bridge(make_robot: Callable[..., FakeKeenon]) -> Iterator[Callable[..., BridgeServer]]:
    """``make_bridge(robot=None, port=0, **robot_options)``: a started reference bridge."""
    made: list[BridgeServer] = []

    def make(robot: Optional[FakeKeenon] = None, port: int = 0, **kw: Any) -> BridgeServer:
        b = BridgeServer(robot or make_robot(**kw), port=port).start()
        made.append(b)
        return b

    yield make
    for b in made:
        try:
            b.close()
        except OSError:
            pass


@pytest.fixture
def bridge(make_bridge: Callable[..., BridgeServer]) -> BridgeServer:
    return make_bridge()
