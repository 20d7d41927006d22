"""OmniAct devices as a LeRobot ``Robot``: :class:`OmniActRobot` wraps any HAL
Arm + Gripper (+ Cameras) with the flat observation/action dicts of
:mod:`.layout`. Built from its config alone it makes the simulated tabletop
(sim arm, gripper and cameras in one world), so LeRobot's recording and
evaluation code can drive the simulator; ``make_robot_from_config`` finds it
by the class-name convention (``OmniActRobotConfig`` -> ``OmniActRobot``).

Defined on first use (:func:`robot_classes`): the module imports without lerobot.
"""

from __future__ import annotations

from typing import Any, Optional

from .layout import Layout

__all__ = ["robot_classes"]

_classes: Optional[tuple[type, type]] = None


def robot_classes() -> tuple[type, type]:
    """``(OmniActRobotConfig, OmniActRobot)``, registered with lerobot as robot type ``omniact``."""
    global _classes
    if _classes is None:
        from ._compat import require_lerobot

        require_lerobot()
        _classes = _define()
    return _classes


def _define() -> tuple[type, type]:
    import atexit
    import weakref
    from dataclasses import dataclass, field

    from lerobot.robots.config import RobotConfig
    from lerobot.robots.robot import Robot

    from omniact_sdk.hal import Arm, Camera, Gripper

    from .recorder import observe

    @RobotConfig.register_subclass("omniact")
    @dataclass(kw_only=True)
    class OmniActRobotConfig(RobotConfig):
        """Used when no devices are given: the simulated tabletop."""

        seed: int = 0
        scene_cameras: tuple[str, ...] = ("front", "wrist")  # ("cameras" is what lerobot checks for its own camera configs)
        height: int = 64
        width: int = 80
        realtime_factor: Optional[float] = 1.0
        grip_force: float = 40.0
        close_below: float = 0.01
        # Once closing, only a command over this opens again (0: any over close_below); a learned
        # policy's command wavers around the close threshold while it holds (the strategy uses 0.03).
        open_above: float = 0.0
        # m: an open command re-targets the fingers only when it moved by more than this
        # (0: every command; the strategy uses 0.004)
        gripper_deadband: float = 0.0
        extra: dict[str, Any] = field(default_factory=dict)

    class OmniActRobot(Robot):
        config_class = OmniActRobotConfig
        name = "omniact"

        def __init__(self, config: OmniActRobotConfig, *, arm: Optional[Arm] = None,
                     gripper: Optional[Gripper] = None, cameras: Optional[dict[str, Camera]] = None) -> None:
            super().__init__(config)
            self.config = config
            self._own = arm is None
            self._world: Any = None
            self._closed = False
            if arm is None:
                self._world, (arm, gripper, cameras) = self._sim_devices(config)
                # lerobot's scripts disconnect but never close a robot: release the world (its render
                # thread and GL context) before the interpreter tears down, or the exit can segfault.
                ref = weakref.ref(self)
                atexit.register(lambda: (r := ref()) is not None and r.close())
            if gripper is None:
                raise ValueError("OmniActRobot needs a gripper with the arm")
            self.arm, self.gripper, self.cameras = arm, gripper, dict(cameras or {})
            self.layout = Layout(tuple(arm.joint_names),
                                 {n: (c.config.height, c.config.width) for n, c in self.cameras.items()})
            self._closing = False
            self._gripper_cmd: Optional[float] = None  # the last open target sent to the fingers

        @staticmethod
        def _sim_devices(config: OmniActRobotConfig) -> tuple[Any, tuple[Any, Any, dict[str, Any]]]:
            from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper
            from omniact_sim_mujoco.world import SimWorld

            world = SimWorld.tabletop(config.seed, realtime_factor=config.realtime_factor)
            cams = {c: SimCamera(SimCameraConfig(camera=c, width=config.width, height=config.height), world=world,
                                 name=c) for c in config.scene_cameras}
            return world, (SimArm(world=world, name="arm"), SimGripper(world=world, name="gripper"), cams)

        @property
        def observation_features(self) -> dict:
            return self.layout.observation_features

        @property
        def action_features(self) -> dict:
            return self.layout.action_features

        @property
        def _devices(self) -> list[Any]:
            return [self.arm, self.gripper, *self.cameras.values()]

        @property
        def is_connected(self) -> bool:
            return all(d.is_active for d in self._devices)

        def connect(self, calibrate: bool = True) -> None:
            from lerobot.utils.errors import DeviceAlreadyConnectedError

            if self.is_connected:
                raise DeviceAlreadyConnectedError(f"{self} already connected")
            for d in self._devices:
                if not d.is_active:
                    d.configure()
                    d.activate()

        @property
        def is_calibrated(self) -> bool:
            return True  # HAL drivers report calibrated units (rad, m)

        def calibrate(self) -> None:
            pass

        def configure(self) -> None:
            pass

        def get_observation(self) -> dict[str, Any]:
            self._need_connection()
            return observe(self.layout, self.arm, self.gripper, self.cameras)

        def send_action(self, action: dict[str, Any]) -> dict[str, Any]:
            """Joint targets (rad, kept inside the joint range; the workspace is still checked) and a
            gripper width (m; under ``close_below`` closes with the grip force). Returns what was
            sent, after the HAL's clipping."""
            self._need_connection()
            joints, width = self.layout.split_action(action)
            joints = tuple(min(max(q, lo), hi) for q, (lo, hi) in zip(joints, self.arm.joint_limits))
            speed = self.arm.config.limits.max_joint_speed
            sent = self.arm.move_joints(joints, speed=speed, wait=False)
            if self._closing and width <= self.config.open_above:
                width = 0.0  # keep squeezing: a wavering command is not a release
            elif width < self.config.close_below:
                if not self._closing:
                    self.gripper.close(force=self.config.grip_force, wait=False)
                    self._closing = True
                width = 0.0
            elif (self._closing or self._gripper_cmd is None or self.config.gripper_deadband <= 0
                  or abs(width - self._gripper_cmd) > self.config.gripper_deadband):
                self._gripper_cmd = width  # as commanded: the dead band compares commands
                self.gripper.move_to(self._open_width(width), wait=False)
                self._closing = False
            # within the dead band the fingers keep their last target
            sent_width = 0.0 if self._closing else self._open_width(self._gripper_cmd or 0.0)
            return self.layout.state_dict(sent.joints, sent_width)

        def _open_width(self, width: float) -> float:
            return min(max(width, 0.0), self.gripper.config.max_width)

        def disconnect(self) -> None:
            from lerobot.utils.errors import DeviceNotConnectedError

            if not self.is_connected:
                raise DeviceNotConnectedError(f"{self} is not connected")
            for d in self._devices:
                d.deactivate()
                if self._own:
                    d.cleanup()  # unconfigured, not finalized: connect() works again

        def close(self) -> None:
            """Release the simulated world this robot built (no-op for devices it was given; idempotent)."""
            if self._own and not self._closed:
                self._closed = True
                for d in self._devices:
                    d.shutdown()
                self._world.close()

        def _need_connection(self) -> None:
            from lerobot.utils.errors import DeviceNotConnectedError

            if not self.is_connected:
                raise DeviceNotConnectedError(f"{self} is not connected")

    OmniActRobotConfig.__module__ = OmniActRobot.__module__ = __name__
    globals().update(OmniActRobotConfig=OmniActRobotConfig, OmniActRobot=OmniActRobot)
    return OmniActRobotConfig, OmniActRobot
