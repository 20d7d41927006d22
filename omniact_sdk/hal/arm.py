"""Arm interface: joint and Cartesian moves, stop, state; limits enforced here."""

from __future__ import annotations

import math
import time
from abc import abstractmethod
from typing import Any, ClassVar, Optional, Sequence

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .device import Device, DeviceConfig, DeviceTimeoutError, SafetyLimitError, command, readable
from .geometry import Box, Pose


class ArmLimits(BaseModel):
    """Safety limits checked before any command reaches the driver."""

    model_config = {"extra": "forbid", "frozen": True, "allow_inf_nan": False}

    workspace: Box = Field(default_factory=Box)
    max_joint_speed: float = Field(default=1.05, gt=0, description="rad/s")
    max_tcp_speed: float = Field(default=0.25, gt=0, description="m/s")
    joint_limits: Optional[tuple[tuple[float, float], ...]] = Field(
        default=None, description="(min, max) in rad for each joint; None: the driver's own"
    )
    max_joint_step: Optional[float] = Field(
        default=None, gt=0, description="rad: a joint target further than this from the current "
        "position is clipped to it (LeRobot's max_relative_target); None: no clipping"
    )

    @model_validator(mode="after")
    def _ordered(self) -> "ArmLimits":
        for i, (lo, hi) in enumerate(self.joint_limits or ()):
            if lo >= hi:
                raise ValueError(f"joint_limits[{i}]: min {lo} must be below max {hi}")
        return self


class ArmConfig(DeviceConfig):
    limits: ArmLimits = Field(default_factory=ArmLimits)
    default_joint_speed: float = Field(default=0.5, gt=0)
    default_tcp_speed: float = Field(default=0.1, gt=0)


class JointCommand(BaseModel):
    """A joint move as sent to the driver: targets after clipping, speed after defaults."""

    model_config = ConfigDict(frozen=True)

    joints: tuple[float, ...]
    speed: float
    clipped: bool = False  # True when max_joint_step shortened the move


class LinearCommand(BaseModel):
    """A Cartesian move as sent to the driver."""

    model_config = ConfigDict(frozen=True)

    pose: Pose
    speed: float


class ArmState(BaseModel):
    joints: tuple[float, ...]
    tcp_pose: Pose
    moving: bool
    timestamp: float


class Arm(Device):
    """A serial manipulator. Drivers implement the ``_do_*`` methods.

    Moves block until done when ``wait`` is true; :meth:`stop` may be called
    from any thread and in any state, and a blocked move then returns. Every
    move returns what was actually sent (after clipping), as LeRobot's
    ``send_action`` does. A driver declares its ``joint_names``; the number of
    joints follows from them.
    """

    kind: ClassVar[str] = "arm"
    Config: ClassVar[type[DeviceConfig]] = ArmConfig
    joint_names: ClassVar[tuple[str, ...]] = ()
    # The driver's own joint range, used when the config sets none; None: one turn each way per joint.
    native_joint_limits: ClassVar[Optional[tuple[tuple[float, float], ...]]] = None

    config: ArmConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        if not self.joint_names:
            raise TypeError(f"{type(self).__name__}: an Arm driver must declare joint_names")
        super().__init__(config, name=name)

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def observation_features(self) -> dict[str, Any]:
        return {"joints": (self.dof,), "tcp_pose": (6,)}

    @property
    def joint_limits(self) -> tuple[tuple[float, float], ...]:
        return (self.config.limits.joint_limits or self.native_joint_limits
                or ((-2 * math.pi, 2 * math.pi),) * self.dof)

    # -- checks ------------------------------------------------------------
    def _check_speed(self, speed: Optional[float], default: float, limit: float, unit: str) -> float:
        speed = default if speed is None else float(speed)
        if not (speed > 0 and math.isfinite(speed)):
            raise SafetyLimitError(f"{self.name}: speed must be a positive number, got {speed}")
        if speed > limit:
            raise SafetyLimitError(f"{self.name}: speed {speed} {unit} exceeds the limit {limit} {unit}")
        return speed

    def check_pose(self, pose: Pose) -> None:
        box = self.config.limits.workspace
        if not all(math.isfinite(v) for v in pose.as_list()):
            raise SafetyLimitError(f"{self.name}: pose has a non-finite value: {pose.as_list()}")
        if not box.contains(pose.x, pose.y, pose.z):
            raise SafetyLimitError(f"{self.name}: target outside the workspace: {box.why_outside(pose.x, pose.y, pose.z)}")

    def check_joints(self, joints: Sequence[float]) -> tuple[float, ...]:
        q = tuple(float(v) for v in joints)
        if len(q) != self.dof:
            raise SafetyLimitError(f"{self.name}: expected {self.dof} joint values, got {len(q)}")
        for name, v, (lo, hi) in zip(self.joint_names, q, self.joint_limits):
            if not (math.isfinite(v) and lo <= v <= hi):
                raise SafetyLimitError(f"{self.name}: joint {name}={v:.3f} rad outside [{lo:.3f}, {hi:.3f}]")
        pose = self.forward_kinematics(q)
        if pose is not None:
            self.check_pose(pose)
        return q

    # -- commands ----------------------------------------------------------
    def clip_joints(self, joints: tuple[float, ...]) -> tuple[tuple[float, ...], bool]:
        """``joints`` limited to ``max_joint_step`` from where the arm is now."""
        step = self.config.limits.max_joint_step
        if step is None:
            return joints, False
        now = self._do_state().joints
        out = tuple(max(c - step, min(c + step, t)) for c, t in zip(now, joints))
        return out, out != joints

    @command
    def move_joints(self, joints: Sequence[float], *, speed: Optional[float] = None,
                    wait: bool = True) -> JointCommand:
        """Move to joint positions (rad) at ``speed`` rad/s; returns the move as sent."""
        q = self.check_joints(joints)
        cfg = self.config
        v = self._check_speed(speed, cfg.default_joint_speed, cfg.limits.max_joint_speed, "rad/s")
        q, clipped = self.clip_joints(q)
        sent = self._do_move_joints(q, v, wait)
        return JointCommand(joints=tuple(sent) if sent is not None else q, speed=v, clipped=clipped)

    @command
    def move_linear(self, pose: Pose, *, speed: Optional[float] = None, wait: bool = True) -> LinearCommand:
        """Move the tool in a straight line to ``pose`` at ``speed`` m/s; returns the move as sent."""
        self.check_pose(pose)
        cfg = self.config
        v = self._check_speed(speed, cfg.default_tcp_speed, cfg.limits.max_tcp_speed, "m/s")
        sent = self._do_move_linear(pose, v, wait)
        return LinearCommand(pose=sent if sent is not None else pose, speed=v)

    def stop(self) -> None:
        """Halt motion now. Allowed in every state; a no-op when not connected."""
        self._halt(self._do_stop)

    @readable
    def get_state(self) -> ArmState:
        return self._do_state()

    @readable
    def wait_until_stopped(self, timeout: float) -> None:
        end = time.monotonic() + timeout
        while self._do_state().moving:
            if time.monotonic() > end:
                raise DeviceTimeoutError(f"{self.name}: still moving after {timeout:.1f} s")
            time.sleep(0.005)

    def forward_kinematics(self, joints: Sequence[float]) -> Optional[Pose]:
        """The tool pose for ``joints``, or None when the driver cannot tell.
        When known, joint moves are checked against the workspace too."""
        return None

    # -- driver ------------------------------------------------------------
    # The move methods may return the target actually sent when the driver
    # changes it (quantisation); None means "as given".
    @abstractmethod
    def _do_move_joints(self, joints: tuple[float, ...], speed: float,
                        wait: bool) -> Optional[tuple[float, ...]]: ...

    @abstractmethod
    def _do_move_linear(self, pose: Pose, speed: float, wait: bool) -> Optional[Pose]: ...

    @abstractmethod
    def _do_stop(self) -> None: ...

    @abstractmethod
    def _do_state(self) -> ArmState: ...
