"""HAL drivers backed by a :class:`SimWorld`: ``sim_mujoco.arm``,
``sim_mujoco.gripper``, ``sim_mujoco.camera`` and ``sim_mujoco.base``.

Each accepts ``world=`` (share an existing world) or finds its world by the
config's ``world`` key in a :class:`WorldRegistry` when it is configured.
The HAL base classes check lifecycle state and safety limits before any of
these ``_do_*`` methods runs.
"""

from __future__ import annotations

import itertools
import time
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Optional, Sequence

from pydantic import Field

from omniact_sdk.hal import (
    Arm,
    ArmConfig,
    ArmLimits,
    ArmState,
    BaseState,
    Box,
    Camera,
    CameraConfig,
    DeviceConfig,
    DeviceNotConnectedError,
    Frame,
    Gripper,
    GripperConfig,
    GripperState,
    MobileBase,
    MobileBaseConfig,
    NavStatus,
    Pose,
    Pose2D,
    SafetyLimitError,
)

from .mjcf_ur5e import JOINT_LIMITS, JOINTS
from .registry import SceneKind, WorldRegistry, default_registry

if TYPE_CHECKING:
    from .world import SimWorld

__all__ = ["SimArm", "SimBase", "SimCamera", "SimGripper"]

_WORLD = Field(default="", description="world key shared by the devices of one scene ('' = the scene's name)")
_SEED = Field(default=0, description="scene seed, used by the first device that builds the world")
_RT = Field(default=None, gt=0, description="None: as fast as possible; 1.0: real time (set by the first device)")


class _WorldFields(DeviceConfig):
    """Config fields every simulated device has: which world it belongs to."""

    world: str = _WORLD
    seed: Optional[int] = _SEED
    realtime_factor: Optional[float] = _RT


class _WorldUser:
    """Mixin: attach to a world at configure, release it at cleanup. Takes the
    ``world=`` / ``registry=`` keywords every simulated driver accepts."""

    scene_kind: ClassVar[SceneKind] = "tabletop"
    config: Any
    name: str

    def __init__(self, config: Any = None, *, name: str = "", world: Optional["SimWorld"] = None,
                 registry: Optional[WorldRegistry] = None) -> None:
        super().__init__(config, name=name)  # type: ignore[call-arg]
        self._given_world = world
        self._registry = registry
        self._world: Optional["SimWorld"] = None

    @property
    def world(self) -> "SimWorld":
        if self._world is None:
            raise DeviceNotConnectedError(f"{self.name}: not attached to a simulator world; call configure() first")
        return self._world

    def _attach(self) -> None:
        cfg = self.config
        kind = getattr(cfg, "scene", None) or self.scene_kind
        if self._given_world is not None:
            world = self._given_world
        else:
            reg = self._registry or default_registry()
            try:
                world = reg.get(cfg.world or kind, scene=kind, seed=cfg.seed, realtime_factor=cfg.realtime_factor)
            except Exception as exc:  # a broken GL or MuJoCo install must read as "cannot connect"
                raise DeviceNotConnectedError(f"{self.name}: cannot start the MuJoCo world: {exc}") from exc
        if world.kind != kind:
            raise DeviceNotConnectedError(f"{self.name}: needs a {kind} world, got a {world.kind} world")
        self._world = world

    def _detach(self) -> None:
        self._world = None


# -- arm ---------------------------------------------------------------------------


class SimArmConfig(ArmConfig, _WorldFields):
    limits: ArmLimits = Field(default_factory=lambda: ArmLimits(
        workspace=Box(min=(-0.3, -0.8, 0.0), max=(0.95, 0.8, 1.0)), max_joint_speed=3.14, max_tcp_speed=1.0))
    default_joint_speed: float = Field(default=0.6, gt=0)
    default_tcp_speed: float = Field(default=0.15, gt=0)


class SimArm(_WorldUser, Arm):
    """The simulated UR5e (joint position servos on MuJoCo joints)."""

    Config = SimArmConfig
    config: SimArmConfig
    joint_names = JOINTS
    native_joint_limits = JOINT_LIMITS

    def _on_configure(self) -> None:
        self._attach()

    def _on_activate(self) -> None:
        rig = self.world.arm
        with self.world.lock:
            rig.ctl.hold()

    def _on_cleanup(self) -> None:
        self._detach()

    def forward_kinematics(self, joints: Sequence[float]) -> Optional[Pose]:
        if self._world is None:
            return None
        return self._world.arm.kin.fk_pose(joints)

    def _wait(self, wait: bool) -> None:
        w = self.world
        if wait:
            w.run_until(lambda: not w.arm.ctl.active)
        else:
            w.wake()

    def _do_move_joints(self, joints: tuple[float, ...], speed: float, wait: bool) -> None:
        self.world.arm.move_joints(joints, speed)
        self._wait(wait)

    def _do_move_linear(self, pose: Pose, speed: float, wait: bool) -> None:
        from .kinematics import IKError, rotvec_to_mat

        try:
            self.world.arm.move_linear((pose.x, pose.y, pose.z), rotvec_to_mat(pose.rx, pose.ry, pose.rz), speed,
                                       self.config.limits.max_joint_speed)
        except IKError as exc:
            raise SafetyLimitError(f"{self.name}: {exc}") from None
        self._wait(wait)

    def _do_stop(self) -> None:
        if self._world is None:
            return
        self._world.arm.stop()
        self._world.wake()

    def _do_state(self) -> ArmState:
        w = self.world
        with w.lock:
            q = w.arm.ctl.q
            moving = w.arm.ctl.active
        return ArmState(joints=tuple(float(v) for v in q), tcp_pose=w.arm.kin.fk_pose(q), moving=moving,
                        timestamp=time.monotonic())


# -- gripper -----------------------------------------------------------------------


class SimGripperConfig(GripperConfig, _WorldFields):
    holding_min_width: float = Field(default=0.004, ge=0, description="m: closed narrower than this means empty")


class SimGripper(_WorldUser, Gripper):
    """The simulated parallel gripper: force-limited finger servos; holding is
    judged like a real gripper's object detection, from the width it stalls at."""

    Config = SimGripperConfig
    config: SimGripperConfig

    def _on_configure(self) -> None:
        self._attach()

    def _on_cleanup(self) -> None:
        self._detach()

    def _do_move(self, width: float, force: float, wait: bool) -> None:
        w = self.world
        w.gripper.command(width, force)
        if wait:
            w.run_until(lambda: not w.gripper.ctl.active)
        else:
            w.wake()

    def _do_stop(self) -> None:
        if self._world is None:
            return
        self._world.gripper.stop()
        self._world.wake()

    def _do_state(self) -> GripperState:
        ctl = self.world.gripper.ctl
        with self.world.lock:
            width, moving, closing = ctl.width, ctl.active, ctl.closing
        holding = closing and not moving and width > self.config.holding_min_width
        return GripperState(width=width, holding=holding, moving=moving, timestamp=time.monotonic())


# -- camera ------------------------------------------------------------------------


class SimCameraConfig(CameraConfig, _WorldFields):
    camera: str = Field(default="front", description="camera name in the scene (tabletop: front, side, wrist; "
                                                      "home: base_camera, overview, living_room_cam)")
    scene: SceneKind = "tabletop"
    depth: bool = Field(default=False, description="also render depth (read_depth(), float32 metres, aligned to "
                                                   "the colour image, as a RealSense gives it)")
    stream: Literal["rgb", "depth"] = Field(default="rgb", description="what read() returns: colour, or depth "
                                                                      "frames (a depth camera as its own device)")


class SimCamera(_WorldUser, Camera):
    """Offscreen RGB (or depth) frames of one scene camera (EGL on the CPU)."""

    Config = SimCameraConfig
    config: SimCameraConfig

    def __init__(self, config: Any = None, *, name: str = "", world: Optional["SimWorld"] = None,
                 registry: Optional[WorldRegistry] = None) -> None:
        super().__init__(config, name=name or (config.camera if isinstance(config, SimCameraConfig) else ""),
                         world=world, registry=registry)
        self._seq = itertools.count(1)

    def _on_configure(self) -> None:
        self._attach()
        cams = self.world.camera_names()
        if self.config.camera not in cams:
            cam = self.config.camera
            self._detach()
            raise DeviceNotConnectedError(f"{self.name}: no camera {cam!r} in the scene; cameras: {', '.join(cams)}")

    def _on_cleanup(self) -> None:
        self._detach()

    def _do_read(self) -> Frame:
        w = self.world
        cfg = self.config
        sim_time = w.time
        if cfg.stream == "depth":
            depth = w.render_depth(cfg.camera, cfg.width, cfg.height)
            return Frame(image=depth, timestamp=time.monotonic(), camera=self.name, seq=next(self._seq),
                         sim_time=sim_time, encoding="32FC1")
        image = w.render(cfg.camera, cfg.width, cfg.height)
        return Frame(image=image, timestamp=time.monotonic(), camera=self.name, seq=next(self._seq), sim_time=sim_time)

    def read_depth(self) -> Optional[Frame]:
        """A depth frame now (float32 metres along the optical axis), or None without ``depth``/``stream``."""
        cfg = self.config
        if not (cfg.depth or cfg.stream == "depth"):
            return None
        w = self.world
        sim_time = w.time
        depth = w.render_depth(cfg.camera, cfg.width, cfg.height)
        return Frame(image=depth, timestamp=time.monotonic(), camera=self.name, seq=next(self._seq),
                     sim_time=sim_time, encoding="32FC1")


# -- mobile base -------------------------------------------------------------------


def _home_places() -> dict[str, Pose2D]:
    from .scene import home_scene

    return {p.name: Pose2D(x=p.x, y=p.y, theta=p.theta) for p in home_scene(None).places}


class SimBaseConfig(MobileBaseConfig, _WorldFields):
    locations: dict[str, Pose2D] = Field(default_factory=_home_places, description="named places on the map")
    max_speed: float = Field(default=0.6, gt=0, le=1.5, description="m/s")


class SimBase(_WorldUser, MobileBase):
    """The simulated wheeled base: plans on the home's 2-D occupancy grid and
    follows the waypoints; walls, furniture and obstacles stop it physically."""

    Config = SimBaseConfig
    config: SimBaseConfig
    scene_kind = "home"

    def _on_configure(self) -> None:
        self._attach()

    def _on_cleanup(self) -> None:
        self._detach()

    def _do_go_to(self, name: str, pose: Pose2D) -> None:
        self.world.base.go_to(name, pose, self.config.max_speed)
        self.world.wake()

    def _do_cancel(self) -> None:
        if self._world is None:
            return
        self._world.base.cancel()
        self._world.wake()

    def _do_status(self) -> BaseState:
        b = self.world.base
        with self.world.lock:
            pose = b.pose2d()
            status, target, message = b.status, b.target, b.message
        here = self._place_at(pose)
        return BaseState(status=status, pose=pose, location=here, target=target, message=message,
                         timestamp=time.monotonic())

    def _place_at(self, pose: Pose2D, radius: float = 0.35) -> Optional[str]:
        best = min(self.config.locations.items(), key=lambda kv: kv[1].distance_to(pose), default=None)
        if best is not None and best[1].distance_to(pose) <= radius:
            return best[0]
        return None


_ = NavStatus  # re-exported for driver users
