"""HAL drivers over any LeRobot ``Robot`` (SO-100/101, Koch, OMX, ... or
:class:`~omniact_lerobot.robot` ``OmniActRobot``): ``lerobot.arm`` and
``lerobot.gripper``, so a user's LeRobot arm becomes an OmniAct device by
configuration::

    [devices.arm]
    driver = "lerobot.arm"
    config = { robot = { type = "so101_follower", port = "/dev/ttyACM0", id = "my_arm" },
               joint_scale = 0.017453 }         # the robot reports degrees: 1 deg in rad
    [devices.gripper]
    driver = "lerobot.gripper"
    config = { link = "arm", gripper_scale = 0.00085 }   # 0-100 -> 0-0.085 m

The two drivers share one robot connection (``link``: the arm device's name).
LeRobot robots take position targets with no trajectory of their own, so a
move streams interpolated targets at ``rate_hz`` at the requested speed, and
``stop()`` ends the stream and holds where the robot is. LeRobot robots report
no tool pose (``tcp_pose`` is zero) and take no Cartesian moves.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any, ClassVar, Optional

from pydantic import Field

from omniact_sdk.hal import (
    Arm, ArmConfig, ArmState, DeviceError, DeviceNotConnectedError, Gripper, GripperConfig,
    GripperState, Pose,
)

__all__ = ["LeRobotArm", "LeRobotArmConfig", "LeRobotGripper", "LeRobotGripperConfig", "RobotLink"]


class RobotLink:
    """One connected LeRobot robot shared by the drivers that use it (refcounted)."""

    _links: ClassVar[dict[str, "RobotLink"]] = {}
    _links_lock: ClassVar[threading.Lock] = threading.Lock()

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        self.lock = threading.RLock()
        self.users = 0
        self.target: dict[str, float] = {}

    @classmethod
    def attach(cls, key: str, make: Any) -> "RobotLink":
        with cls._links_lock:
            link = cls._links.get(key)
            if link is None:
                link = cls._links[key] = cls(make())
            if link.users == 0 and not link.robot.is_connected:
                try:
                    link.robot.connect()
                except Exception as exc:
                    del cls._links[key]
                    raise DeviceNotConnectedError(f"cannot connect the LeRobot robot {key!r}: {exc}") from exc
            link.users += 1
            return link

    @classmethod
    def detach(cls, key: str) -> None:
        with cls._links_lock:
            link = cls._links.get(key)
            if link is None:
                return
            link.users -= 1
            if link.users <= 0:
                del cls._links[key]
                if link.robot.is_connected:
                    link.robot.disconnect()

    def observe(self) -> dict[str, Any]:
        with self.lock:
            return self.robot.get_observation()

    def send(self, partial: dict[str, float]) -> dict[str, Any]:
        """Send ``partial`` merged into the last full target (a robot takes whole actions)."""
        with self.lock:
            if not self.target:
                obs = self.robot.get_observation()
                self.target = {k: float(obs[k]) for k in self.robot.action_features}
            self.target.update(partial)
            return self.robot.send_action(dict(self.target))


def _build_robot(spec: dict[str, Any]) -> Any:
    from ._compat import require_lerobot

    require_lerobot()
    from lerobot.robots.config import RobotConfig
    from lerobot.robots.utils import make_robot_from_config

    spec = dict(spec)
    kind = spec.pop("type", "")
    if kind == "omniact":
        from .robot import robot_classes

        robot_classes()
    try:
        config_cls = RobotConfig.get_choice_class(kind)
    except Exception:
        raise DeviceError(f"unknown LeRobot robot type {kind!r}; known: "
                          f"{', '.join(sorted(RobotConfig.get_known_choices()))}") from None
    return make_robot_from_config(config_cls(**spec))


class LeRobotArmConfig(ArmConfig):
    robot: dict[str, Any] = Field(default_factory=dict, description="the LeRobot robot config: type and its fields")
    link: str = Field(default="", description="share this robot connection name ('' = the device's name)")
    joints: tuple[str, ...] = Field(default=(), description="motor names ('' = every .pos key but the gripper's)")
    gripper_key: str = Field(default="gripper.pos", description="the robot's gripper motor key (not an arm joint)")
    joint_scale: float = Field(default=1.0, gt=0, description="rad per robot unit (pi/180 for degrees)")
    rate_hz: float = Field(default=30.0, gt=0, le=500, description="target stream rate during a move")
    tolerance: float = Field(default=0.01, gt=0, description="rad: a joint this close to its target has arrived")
    settle_timeout: float = Field(default=3.0, gt=0, description="s to wait for the robot to reach the last target")


class LeRobotArm(Arm):
    """A HAL Arm over a LeRobot robot's position-controlled motors."""

    Config = LeRobotArmConfig
    config: LeRobotArmConfig
    joint_names: ClassVar[tuple[str, ...]] = ("joint",)  # replaced per instance from the robot's features

    def __init__(self, config: Any = None, *, name: str = "", robot: Any = None) -> None:
        super().__init__(config, name=name)
        self._robot = robot
        self._link: Optional[RobotLink] = None
        self._stop = threading.Event()
        self._mover: Optional[threading.Thread] = None
        self._moving = False
        self.joint_names = self._joints_of(robot) if robot is not None else tuple(self.config.joints) or ("joint",)

    def _joints_of(self, robot: Any) -> tuple[str, ...]:
        if self.config.joints:
            return tuple(self.config.joints)
        return tuple(k[:-4] for k in robot.action_features if k.endswith(".pos") and k != self.config.gripper_key)

    @property
    def link_key(self) -> str:
        return self.config.link or self.name

    def _on_configure(self) -> None:
        self._link = RobotLink.attach(self.link_key, lambda: self._robot or _build_robot(self.config.robot))
        self.joint_names = self._joints_of(self._link.robot)

    def _on_cleanup(self) -> None:
        self._end_move()
        RobotLink.detach(self.link_key)
        self._link = None

    @property
    def link(self) -> RobotLink:
        if self._link is None:
            raise DeviceNotConnectedError(f"{self.name}: not connected; call configure() first")
        return self._link

    def _joints_now(self) -> tuple[float, ...]:
        obs = self.link.observe()
        return tuple(float(obs[f"{j}.pos"]) * self.config.joint_scale for j in self.joint_names)

    def _send(self, q: tuple[float, ...]) -> tuple[float, ...]:
        s = self.config.joint_scale
        sent = self.link.send({f"{j}.pos": v / s for j, v in zip(self.joint_names, q)})
        return tuple(float(sent.get(f"{j}.pos", v / s)) * s for j, v in zip(self.joint_names, q))

    def _stream(self, q1: tuple[float, ...], speed: float) -> None:
        q0 = self._joints_now()
        span = max((abs(b - a) for a, b in zip(q0, q1)), default=0.0)
        steps = max(1, math.ceil(span / speed * self.config.rate_hz))
        period = 1.0 / self.config.rate_hz
        try:
            for i in range(1, steps + 1):
                if self._stop.is_set():
                    return
                s = i / steps
                self._send(tuple(a + s * (b - a) for a, b in zip(q0, q1)))
                if self._stop.wait(period):
                    return
            end = time.monotonic() + self.config.settle_timeout
            while not self._stop.is_set() and time.monotonic() < end:
                if max(abs(a - b) for a, b in zip(self._joints_now(), q1)) <= self.config.tolerance:
                    return
                time.sleep(0.01)
        finally:
            self._moving = False

    def _end_move(self) -> None:
        self._stop.set()
        if self._mover is not None and self._mover is not threading.current_thread():
            self._mover.join(timeout=2.0)
        self._mover = None

    def _do_move_joints(self, joints: tuple[float, ...], speed: float, wait: bool) -> None:
        self._end_move()
        self._stop.clear()
        self._moving = True
        if wait:
            self._stream(joints, speed)
        else:
            self._mover = threading.Thread(target=self._stream, args=(joints, speed), daemon=True,
                                           name=f"{self.name}-move")
            self._mover.start()

    def _do_move_linear(self, pose: Pose, speed: float, wait: bool) -> None:
        raise DeviceError(f"{self.name}: a LeRobot robot takes joint targets only (no Cartesian moves)")

    def _do_stop(self) -> None:
        self._stop.set()
        if self._link is None:
            return
        # Hold where the robot is now, not at the last streamed target.
        self._send(self._joints_now())
        if self._mover is not None and self._mover is not threading.current_thread():
            self._mover.join(timeout=2.0)

    def _do_state(self) -> ArmState:
        return ArmState(joints=self._joints_now(), tcp_pose=Pose(x=0.0, y=0.0, z=0.0), moving=self._moving,
                        timestamp=time.monotonic())


class LeRobotGripperConfig(GripperConfig):
    link: str = Field(description="the name of the lerobot.arm device whose robot has this gripper")
    gripper_key: str = Field(default="gripper.pos")
    gripper_scale: float = Field(default=1.0, gt=0, description="m per robot unit")
    tolerance: float = Field(default=0.002, gt=0, description="m")
    settle_timeout: float = Field(default=2.0, gt=0)


class LeRobotGripper(Gripper):
    """The gripper motor of a LeRobot robot as a HAL Gripper (no force control: ``force`` is checked, not sent;
    holding is unknown)."""

    Config = LeRobotGripperConfig
    config: LeRobotGripperConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._link: Optional[RobotLink] = None
        self._target: Optional[float] = None
        self._stop = threading.Event()
        self._last = (0.0, -1.0)  # (time the width last changed, that width)

    def _on_configure(self) -> None:
        link = RobotLink._links.get(self.config.link)
        if link is None:
            raise DeviceNotConnectedError(f"{self.name}: no connected lerobot.arm link {self.config.link!r} "
                                          "(configure that arm first)")
        self._link = RobotLink.attach(self.config.link, lambda: link.robot)
        if self.config.gripper_key not in link.robot.action_features:
            RobotLink.detach(self.config.link)
            self._link = None
            raise DeviceNotConnectedError(f"{self.name}: the robot has no {self.config.gripper_key!r} motor")

    def _on_cleanup(self) -> None:
        RobotLink.detach(self.config.link)
        self._link = None

    def _width(self) -> float:
        assert self._link is not None
        return float(self._link.observe()[self.config.gripper_key]) * self.config.gripper_scale

    def _do_move(self, width: float, force: float, wait: bool) -> None:
        assert self._link is not None
        self._stop.clear()
        self._target = width
        self._last = (time.monotonic(), self._width())
        self._link.send({self.config.gripper_key: width / self.config.gripper_scale})
        if wait:
            end = time.monotonic() + self.config.settle_timeout
            last = self._width()
            while not self._stop.is_set() and time.monotonic() < end:
                time.sleep(0.02)
                now = self._width()
                if abs(now - width) <= self.config.tolerance or abs(now - last) < 1e-5:  # arrived or stalled
                    break
                last = now

    def _do_stop(self) -> None:
        self._stop.set()
        if self._link is not None:
            w = self._width()
            self._target = w
            self._link.send({self.config.gripper_key: w / self.config.gripper_scale})

    def _do_state(self) -> GripperState:
        w = self._width()
        now = time.monotonic()
        if abs(w - self._last[1]) > 1e-5:
            self._last = (now, w)
        # Moving: short of the target and still changing (fingers stalled on an object have stopped).
        moving = (self._target is not None and abs(w - self._target) > self.config.tolerance
                  and now - self._last[0] < 0.15)
        return GripperState(width=w, holding=None, moving=moving, timestamp=time.monotonic())
