"""The core HAL contract suite, run against every sim driver."""

from __future__ import annotations

from typing import Any, Callable

import pytest

from omniact_sdk.testing.hal_contract import ArmContract, CameraContract, GripperContract, MobileBaseContract

pytestmark = pytest.mark.sim


class TestSimArm(ArmContract):
    @pytest.fixture
    def make_device(self, make_world: Callable[..., Any]) -> Callable[[], Any]:
        from omniact_sim_mujoco.drivers import SimArm

        # Real time x2 so a 2 s move lasts long enough for the contract's stop-during-move check.
        return lambda: SimArm(world=make_world("tabletop", 0, realtime_factor=2.0), name="arm")

    @pytest.fixture
    def far_joint_target(self) -> tuple[float, ...]:
        return (0.9, -1.6, 1.5, -1.4, -1.571, 0.8)


class TestSimGripper(GripperContract):
    @pytest.fixture
    def make_device(self, make_world: Callable[..., Any]) -> Callable[[], Any]:
        from omniact_sim_mujoco.drivers import SimGripper

        # Paced like the arm: faster than real time the fingers close before a stop() can reach them.
        return lambda: SimGripper(world=make_world("tabletop", 0, realtime_factor=2.0), name="gripper")


class TestSimTabletopCamera(CameraContract):
    @pytest.fixture
    def make_device(self, tabletop: Any) -> Callable[[], Any]:
        from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig

        return lambda: SimCamera(SimCameraConfig(camera="wrist", width=160, height=120), world=tabletop)


class TestSimBaseCamera(CameraContract):
    @pytest.fixture
    def make_device(self, home: Any) -> Callable[[], Any]:
        from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig

        return lambda: SimCamera(SimCameraConfig(camera="base_camera", scene="home"), world=home)


class TestSimBase(MobileBaseContract):
    @pytest.fixture
    def make_device(self, make_world: Callable[..., Any]) -> Callable[[], Any]:
        from omniact_sim_mujoco.drivers import SimBase

        # 5x real time: the cancel check needs the base still on its way after 50 ms.
        return lambda: SimBase(world=make_world("home", 0, realtime_factor=5.0), name="base")
