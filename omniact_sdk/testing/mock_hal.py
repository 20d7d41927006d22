"""Mock hardware: an Arm, Gripper, MobileBase and Camera that follow their
commands in time, like ros2_control's ``mock_components``.

They implement the same HAL interfaces as the real drivers (so the lifecycle
guards and safety limits run unchanged) and pass the contract suite in
:mod:`omniact_sdk.testing.hal_contract`. Motion happens on a background thread
at the commanded speed times ``speed_scale`` after ``latency`` seconds; faults
are injected through :attr:`MockDevice.faults`::

    arm = MockArm(MockArmConfig(speed_scale=10.0))
    arm.faults.fail("activate", DeviceNotConnectedError("cable"))  # next activate() raises
    arm.faults.stall_at(0.5)                                      # next move stops half-way

A mock has no kinematics: joint moves change the joints, Cartesian moves the
tool pose, each followed on its own.
"""

from __future__ import annotations

import itertools
import math
import threading
import time
from typing import Any, Callable, ClassVar, Optional, Sequence

from pydantic import Field

from ..hal import (
    Arm,
    ArmConfig,
    ArmState,
    BaseState,
    Camera,
    CameraConfig,
    Frame,
    Gripper,
    GripperConfig,
    GripperState,
    MobileBase,
    MobileBaseConfig,
    NavStatus,
    Pose,
    Pose2D,
)

__all__ = [
    "Faults",
    "MockArm", "MockArmConfig",
    "MockBase", "MockBaseConfig",
    "MockCamera", "MockCameraConfig",
    "MockGripper", "MockGripperConfig",
]

_TIMING = dict(
    latency=Field(default=0.0, ge=0, le=10, description="s between a command and the start of motion"),
    speed_scale=Field(default=1.0, gt=0, le=1000, description="motion runs this many times the commanded speed"),
)


class Faults:
    """Faults to inject into one mock device (thread-safe).

    Points: ``configure``, ``activate``, ``deactivate``, ``cleanup``, ``move``
    (any motion command), ``stop``, ``state``, ``read``.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._raise: dict[str, list[BaseException]] = {}
        self._stall: Optional[float] = None

    def fail(self, point: str, error: BaseException, times: int = 1) -> None:
        """The next ``times`` calls at ``point`` raise ``error``."""
        with self._lock:
            self._raise.setdefault(point, []).extend([error] * times)

    def stall_at(self, fraction: float) -> None:
        """The next move stops (and stays stopped) at ``fraction`` of its way."""
        if not 0.0 <= fraction < 1.0:
            raise ValueError(f"stall fraction must be in [0, 1), got {fraction}")
        with self._lock:
            self._stall = fraction

    def clear(self) -> None:
        with self._lock:
            self._raise.clear()
            self._stall = None

    def check(self, point: str) -> None:
        with self._lock:
            pending = self._raise.get(point)
            error = pending.pop(0) if pending else None
        if error is not None:
            raise error

    def take_stall(self) -> Optional[float]:
        with self._lock:
            stall, self._stall = self._stall, None
        return stall


class _Motion:
    """Interpolates a vector from start to goal over ``duration`` on a thread;
    ``stop()`` freezes it where it is."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.stalled = False

    def start(self, read: Callable[[], Sequence[float]], write: Callable[[tuple[float, ...]], None],
              goal: Sequence[float], duration: float, latency: float, stall: Optional[float],
              done: Callable[[bool], None] = lambda reached: None) -> None:
        self.stop()
        self._stop = threading.Event()
        stop = self._stop
        self.stalled = False
        start = tuple(read())
        goal = tuple(goal)
        end_at = 1.0 if stall is None else stall

        def run() -> None:
            if latency and stop.wait(latency):
                done(False)
                return
            t0 = time.monotonic()
            while True:
                f = min(end_at, (time.monotonic() - t0) / duration) if duration > 0 else end_at
                write(tuple(a + (b - a) * f for a, b in zip(start, goal)))
                if f >= end_at:
                    self.stalled = stall is not None
                    done(stall is None)
                    return
                if stop.wait(0.002):
                    done(False)
                    return

        thread = threading.Thread(target=run, name="mock-motion", daemon=True)
        thread.start()
        self._thread = thread  # only once started: a stop() from another thread may join it at any time

    @property
    def moving(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def wait(self) -> None:
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join()

    def stop(self) -> None:
        self._stop.set()
        self.wait()


# -- arm ---------------------------------------------------------------------------


class MockArmConfig(ArmConfig):
    latency: float = _TIMING["latency"]
    speed_scale: float = _TIMING["speed_scale"]
    initial_joints: tuple[float, ...] = Field(default=(0.0,) * 6)
    initial_pose: Pose = Field(default_factory=lambda: Pose(x=0.3, y=0.0, z=0.3, rx=math.pi, ry=0.0, rz=0.0))


class MockArm(Arm):
    """Six joints that follow joint moves, and a tool pose that follows linear moves."""

    Config = MockArmConfig
    config: MockArmConfig
    joint_names: ClassVar[tuple[str, ...]] = tuple(f"joint_{i}" for i in range(1, 7))

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self.faults = Faults()
        self._joints_motion = _Motion()
        self._pose_motion = _Motion()
        self._q = tuple(self.config.initial_joints)
        self._pose = self.config.initial_pose
        #: Every move the driver received, in order: ("joints" | "linear", target, speed).
        self.commands: list[tuple[str, Any, float]] = []
        #: How many times the driver was told to stop.
        self.stops = 0

    @property
    def joints(self) -> tuple[float, ...]:
        """The joints now, in any lifecycle state (for tests and mock cameras)."""
        return self._q

    def _on_configure(self) -> None:
        self.faults.check("configure")

    def _on_activate(self) -> None:
        self.faults.check("activate")

    def _on_deactivate(self) -> None:
        self.faults.check("deactivate")
        self._do_stop()

    def _on_cleanup(self) -> None:
        self.faults.check("cleanup")

    def _set_q(self, q: tuple[float, ...]) -> None:
        self._q = q

    def _set_pose(self, v: tuple[float, ...]) -> None:
        self._pose = Pose.from_list(list(v))

    def _do_move_joints(self, joints: tuple[float, ...], speed: float, wait: bool) -> None:
        self.faults.check("move")
        self.commands.append(("joints", joints, speed))
        travel = max(abs(a - b) for a, b in zip(self._q, joints))
        self._joints_motion.start(lambda: self._q, self._set_q, joints, travel / (speed * self.config.speed_scale),
                                  self.config.latency, self.faults.take_stall())
        if wait:
            self._joints_motion.wait()

    def _do_move_linear(self, pose: Pose, speed: float, wait: bool) -> None:
        self.faults.check("move")
        self.commands.append(("linear", pose, speed))
        travel = self._pose.distance_to(pose)
        self._pose_motion.start(lambda: self._pose.as_list(), self._set_pose, pose.as_list(),
                                travel / (speed * self.config.speed_scale), self.config.latency,
                                self.faults.take_stall())
        if wait:
            self._pose_motion.wait()

    def _do_stop(self) -> None:
        self.faults.check("stop")
        self.stops += 1
        self._joints_motion.stop()
        self._pose_motion.stop()

    def _do_state(self) -> ArmState:
        self.faults.check("state")
        return ArmState(joints=self._q, tcp_pose=self._pose,
                        moving=self._joints_motion.moving or self._pose_motion.moving, timestamp=time.monotonic())


# -- gripper -----------------------------------------------------------------------


class MockGripperConfig(GripperConfig):
    latency: float = _TIMING["latency"]
    speed_scale: float = _TIMING["speed_scale"]
    finger_speed: float = Field(default=0.15, gt=0, description="m/s")
    object_width: Optional[float] = Field(default=None, ge=0, description="an object between the fingers (m)")


class MockGripper(Gripper):
    """Fingers that move at ``finger_speed``; closing stops on an object as wide
    as :attr:`object_width`, which then counts as held."""

    Config = MockGripperConfig
    config: MockGripperConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self.faults = Faults()
        self._motion = _Motion()
        self._w = self.config.max_width
        self._closing = False
        #: The object between the fingers, as a width (m); None: nothing there.
        self.object_width: Optional[float] = self.config.object_width

    def _on_configure(self) -> None:
        self.faults.check("configure")

    def _on_activate(self) -> None:
        self.faults.check("activate")

    def _on_deactivate(self) -> None:
        self.faults.check("deactivate")
        self._do_stop()

    def _on_cleanup(self) -> None:
        self.faults.check("cleanup")

    def _set_w(self, v: tuple[float, ...]) -> None:
        self._w = v[0]

    def _do_move(self, width: float, force: float, wait: bool) -> None:
        self.faults.check("move")
        self._closing = width < self._w
        goal = width
        if self._closing and self.object_width is not None and self.object_width > width:
            goal = min(self._w, self.object_width)  # the fingers stop on the object
        duration = abs(self._w - goal) / (self.config.finger_speed * self.config.speed_scale)
        self._motion.start(lambda: (self._w,), self._set_w, (goal,), duration, self.config.latency,
                           self.faults.take_stall())
        if wait:
            self._motion.wait()

    def _do_stop(self) -> None:
        self.faults.check("stop")
        self._motion.stop()

    def _do_state(self) -> GripperState:
        self.faults.check("state")
        moving = self._motion.moving
        holding = (self._closing and not moving and self.object_width is not None
                   and abs(self._w - self.object_width) < 1e-6)
        return GripperState(width=self._w, holding=holding, moving=moving, timestamp=time.monotonic())


# -- mobile base -------------------------------------------------------------------


class MockBaseConfig(MobileBaseConfig):
    latency: float = _TIMING["latency"]
    speed_scale: float = _TIMING["speed_scale"]
    start: Pose2D = Field(default_factory=lambda: Pose2D(x=0.0, y=0.0))


class MockBase(MobileBase):
    """Drives in a straight line to a place at ``max_speed``; a stalled move
    ends BLOCKED (an obstacle), a cancelled one CANCELLED."""

    Config = MockBaseConfig
    config: MockBaseConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self.faults = Faults()
        self._motion = _Motion()
        self._pose = self.config.start
        self._status = NavStatus.IDLE
        self._target: Optional[str] = None
        self._message = ""
        self._lock = threading.Lock()

    def _on_configure(self) -> None:
        self.faults.check("configure")

    def _on_activate(self) -> None:
        self.faults.check("activate")

    def _on_deactivate(self) -> None:
        self.faults.check("deactivate")
        self._do_cancel()

    def _on_cleanup(self) -> None:
        self.faults.check("cleanup")

    def _set_pose(self, v: tuple[float, ...]) -> None:
        self._pose = Pose2D(x=v[0], y=v[1], theta=v[2])

    def _do_go_to(self, name: str, pose: Pose2D) -> None:
        self.faults.check("move")
        self._motion.stop()
        with self._lock:
            self._status, self._target, self._message = NavStatus.MOVING, name, ""
        stall = self.faults.take_stall()

        def done(reached: bool) -> None:
            with self._lock:
                if reached:
                    self._status = NavStatus.ARRIVED
                elif self._motion.stalled:
                    self._status, self._message = NavStatus.BLOCKED, "an obstacle blocks the way"
                else:
                    self._status = NavStatus.CANCELLED

        start = self._pose
        duration = start.distance_to(pose) / (self.config.max_speed * self.config.speed_scale)
        self._motion.start(lambda: (self._pose.x, self._pose.y, self._pose.theta), self._set_pose,
                           (pose.x, pose.y, pose.theta), duration, self.config.latency, stall, done)

    def _do_cancel(self) -> None:
        self.faults.check("stop")
        self._motion.stop()

    def _do_status(self) -> BaseState:
        self.faults.check("state")
        with self._lock:
            status, target, message = self._status, self._target, self._message
        pose = self._pose
        here = next((n for n, p in self.config.locations.items() if p.distance_to(pose) < 0.05), None)
        return BaseState(status=status, pose=pose, location=here, target=target, message=message,
                         timestamp=time.monotonic())


# -- camera ------------------------------------------------------------------------


class MockCameraConfig(CameraConfig):
    latency: float = _TIMING["latency"]
    speed_scale: float = _TIMING["speed_scale"]
    colour: tuple[int, int, int] = Field(default=(40, 40, 40), description="background RGB")


class MockCamera(Camera):
    """Frames of a flat background with the rectangles in :attr:`blobs` painted
    on it (``label -> (u0, v0, u1, v1, (r, g, b))``), so a detector has
    something to find. ``latency`` is the exposure time of one frame."""

    Config = MockCameraConfig
    config: MockCameraConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self.faults = Faults()
        self._seq = itertools.count(1)
        self.blobs: dict[str, tuple[int, int, int, int, tuple[int, int, int]]] = {}

    def _on_configure(self) -> None:
        self.faults.check("configure")

    def _on_activate(self) -> None:
        self.faults.check("activate")

    def _on_cleanup(self) -> None:
        self.faults.check("cleanup")

    def _do_read(self) -> Frame:
        import numpy as np

        self.faults.check("read")
        if self.config.latency:
            time.sleep(self.config.latency / self.config.speed_scale)
        cfg = self.config
        img = np.empty((cfg.height, cfg.width, 3), dtype=np.uint8)
        img[:] = cfg.colour
        for u0, v0, u1, v1, rgb in list(self.blobs.values()):
            img[max(0, v0):max(0, v1), max(0, u0):max(0, u1)] = rgb
        return Frame(image=img, timestamp=time.monotonic(), camera=self.name, seq=next(self._seq))
