"""The HAL base classes run their own contract suite against small in-test
drivers (kinematic, thread-timed), proving the suite and the guards work.
The real stand-in hardware (MuJoCo) runs the same suite in plugins/sim_mujoco."""

from __future__ import annotations

import threading
import time

import pytest

from omniact_sdk.hal import (
    Arm, ArmConfig, ArmLimits, ArmState, BaseState, Box, Camera, CameraConfig, Frame, Gripper,
    GripperState, MobileBase, MobileBaseConfig, NavStatus, Pose, Pose2D, SafetyLimitError,
)
from omniact_sdk.testing.hal_contract import ArmContract, CameraContract, GripperContract, MobileBaseContract


class TimedArm(Arm):
    """Moves joints linearly in time on a background thread."""

    def _on_configure(self):
        self._q = [0.0] * 6
        self._stop = threading.Event()
        self._thread = None

    def _do_move_joints(self, joints, speed, wait):
        self._stop.clear()
        start, goal = list(self._q), list(joints)
        duration = max(abs(a - b) for a, b in zip(start, goal)) / speed

        def run():
            t0 = time.monotonic()
            while not self._stop.is_set():
                f = min(1.0, (time.monotonic() - t0) / duration) if duration else 1.0
                self._q = [a + (b - a) * f for a, b in zip(start, goal)]
                if f >= 1.0:
                    break
                time.sleep(0.002)

        self._thread = threading.Thread(target=run, daemon=True)
        self._thread.start()
        if wait:
            self._thread.join()

    def _do_move_linear(self, pose, speed, wait):
        raise NotImplementedError

    def _do_stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def _do_state(self):
        moving = self._thread is not None and self._thread.is_alive()
        return ArmState(joints=tuple(self._q), tcp_pose=Pose(x=0.3, y=0, z=0.3), moving=moving,
                        timestamp=time.monotonic())


class InstantGripper(Gripper):
    def _on_configure(self):
        self._w = 0.0

    def _do_move(self, width, force, wait):
        self._w = width
        return self._do_state()

    def _do_stop(self):
        pass

    def _do_state(self):
        return GripperState(width=self._w, holding=False)


class TimedBase(MobileBase):
    def _on_configure(self):
        self._pose = Pose2D(x=0, y=0)
        self._st = BaseState(status=NavStatus.IDLE, pose=self._pose, location="dock")
        self._cancel = threading.Event()

    def _do_go_to(self, name, pose):
        self._cancel.clear()
        self._st = BaseState(status=NavStatus.MOVING, pose=self._pose, target=name)

        def run():
            start = self._pose
            dist = start.distance_to(pose)
            t0 = time.monotonic()
            while not self._cancel.is_set():
                f = min(1.0, (time.monotonic() - t0) * self.config.max_speed * 10 / max(dist, 1e-9))
                self._pose = Pose2D(x=start.x + (pose.x - start.x) * f, y=start.y + (pose.y - start.y) * f)
                if f >= 1.0:
                    self._st = BaseState(status=NavStatus.ARRIVED, pose=self._pose, location=name)
                    return
                time.sleep(0.005)
            self._st = BaseState(status=NavStatus.CANCELLED, pose=self._pose, target=name)

        threading.Thread(target=run, daemon=True).start()

    def _do_cancel(self):
        self._cancel.set()

    def _do_status(self):
        return self._st


class NoiseCamera(Camera):
    def _on_configure(self):
        self._seq = 0

    def _do_read(self):
        import numpy as np

        self._seq += 1
        img = np.zeros((self.config.height, self.config.width, 3), dtype=np.uint8)
        return Frame(image=img, timestamp=time.monotonic(), camera=self.name, seq=self._seq)


class TestTimedArm(ArmContract):
    @pytest.fixture
    def make_device(self):
        return lambda: TimedArm(ArmConfig(limits=ArmLimits(workspace=Box(min=(-1, -1, 0), max=(1, 1, 1)))))

    @pytest.fixture
    def far_joint_target(self):
        return (1.0, -1.0, 1.0, -1.0, 1.0, 0.5)


class TestInstantGripper(GripperContract):
    @pytest.fixture
    def make_device(self):
        return InstantGripper


PLACES = {"dock": Pose2D(x=0, y=0), "entrance": Pose2D(x=4, y=1), "kitchen": Pose2D(x=-2, y=3),
          "bedroom": Pose2D(x=9, y=9)}


class TestTimedBase(MobileBaseContract):
    @pytest.fixture
    def make_device(self):
        return lambda: TimedBase(MobileBaseConfig(locations=PLACES, allowed_locations=["dock", "entrance", "kitchen"]))

    def test_place_not_allowed_is_refused(self, active):
        with pytest.raises(SafetyLimitError, match="not in allowed_locations"):
            active.go_to("bedroom")

    def test_place_names_ignore_case_and_spaces(self, active):
        assert active.resolve("Entrance")[0] == "entrance"


class TestNoiseCamera(CameraContract):
    @pytest.fixture
    def make_device(self):
        return lambda: NoiseCamera(CameraConfig(width=64, height=48), name="wrist")


def test_configs_are_closed_and_checked():
    with pytest.raises(ValueError, match="extra"):
        ArmConfig(speed=1)
    with pytest.raises(ValueError, match="below max"):
        Box(min=(0, 0, 0), max=(1, -1, 1))
    with pytest.raises(ValueError, match="not in locations"):
        MobileBaseConfig(locations={"a": Pose2D(x=0, y=0)}, allowed_locations=["b"])
    arm = TimedArm({"default_joint_speed": 0.2})
    assert arm.config.default_joint_speed == 0.2


def test_joint_move_checked_against_workspace_through_fk():
    class FkArm(TimedArm):
        def forward_kinematics(self, joints):
            return Pose(x=joints[0], y=0.0, z=0.5)

    with FkArm(ArmConfig(limits=ArmLimits(workspace=Box(min=(-0.5, -1, 0), max=(0.5, 1, 1))))) as arm:
        with pytest.raises(SafetyLimitError, match="workspace"):
            arm.move_joints([0.9, 0, 0, 0, 0, 0])
        arm.move_joints([0.4, 0, 0, 0, 0, 0])
