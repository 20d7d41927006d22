"""The HAL base classes run their own contract suite against the core's mock
hardware (omniact_sdk.testing.mock_hal), proving the suite, the guards and the
mocks work. The real stand-in hardware (MuJoCo) runs the same suite in
plugins/sim_mujoco."""

from __future__ import annotations

import time

import pytest

from omniact_sdk.hal import (
    Arm, ArmConfig, ArmLimits, Box, CameraConfig, DeviceNotConnectedError, DeviceStateError, Gripper,
    GripperCommand, GripperState, LifecycleState, MobileBaseConfig, NavStatus, Pose, Pose2D, SafetyLimitError,
)
from omniact_sdk.testing.hal_contract import ArmContract, CameraContract, GripperContract, MobileBaseContract
from omniact_sdk.testing.mock_hal import (
    MockArm, MockArmConfig, MockBase, MockBaseConfig, MockCamera, MockCameraConfig, MockGripper,
    MockGripperConfig,
)

WORKSPACE = ArmLimits(workspace=Box(min=(-1, -1, 0), max=(1, 1, 1)))


class TestMockArm(ArmContract):
    @pytest.fixture
    def make_device(self):
        return lambda: MockArm(MockArmConfig(limits=WORKSPACE))

    @pytest.fixture
    def far_joint_target(self):
        return (1.0, -1.0, 1.0, -1.0, 1.0, 0.5)


class TestMockGripper(GripperContract):
    @pytest.fixture
    def make_device(self):
        return lambda: MockGripper(MockGripperConfig(speed_scale=20.0))

    @pytest.fixture
    def make_device_with_object(self):
        return lambda: MockGripper(MockGripperConfig(speed_scale=20.0, object_width=0.03))


PLACES = {"dock": Pose2D(x=0, y=0), "entrance": Pose2D(x=4, y=1), "kitchen": Pose2D(x=-2, y=3),
          "bedroom": Pose2D(x=9, y=9)}


class TestMockBase(MobileBaseContract):
    @pytest.fixture
    def make_device(self):
        return lambda: MockBase(MockBaseConfig(locations=PLACES, allowed_locations=["dock", "entrance", "kitchen"],
                                               speed_scale=10.0))

    def test_place_not_allowed_is_refused(self, active):
        with pytest.raises(SafetyLimitError, match="not in allowed_locations"):
            active.go_to("bedroom")

    def test_place_names_ignore_case_and_spaces(self, active):
        assert active.resolve("Entrance")[0] == "entrance"


class TestMockCamera(CameraContract):
    @pytest.fixture
    def make_device(self):
        return lambda: MockCamera(MockCameraConfig(width=64, height=48), name="wrist")


def test_configs_are_closed_and_checked():
    with pytest.raises(ValueError, match="extra"):
        ArmConfig(speed=1)
    with pytest.raises(ValueError, match="below max"):
        Box(min=(0, 0, 0), max=(1, -1, 1))
    with pytest.raises(ValueError, match="not in locations"):
        MobileBaseConfig(locations={"a": Pose2D(x=0, y=0)}, allowed_locations=["b"])
    arm = MockArm({"default_joint_speed": 0.2})
    assert arm.config.default_joint_speed == 0.2


def test_joint_move_checked_against_workspace_through_fk():
    class FkArm(MockArm):
        def forward_kinematics(self, joints):
            return Pose(x=joints[0], y=0.0, z=0.5)

    with FkArm(ArmConfig(limits=ArmLimits(workspace=Box(min=(-0.5, -1, 0), max=(0.5, 1, 1))))) as arm:
        with pytest.raises(SafetyLimitError, match="workspace"):
            arm.move_joints([0.9, 0, 0, 0, 0, 0])
        arm.move_joints([0.4, 0, 0, 0, 0, 0])


# -- the base classes enforce their interface ------------------------------------


def test_a_driver_missing_a_command_method_cannot_be_built():
    class Half(Gripper):  # no _do_move
        def _do_stop(self):
            pass

        def _do_state(self):
            return GripperState(width=0.0)

    with pytest.raises(TypeError, match="_do_move"):
        Half()


def test_an_arm_driver_must_name_its_joints():
    class Nameless(MockArm):
        joint_names = ()

    with pytest.raises(TypeError, match="joint_names"):
        Nameless()
    assert MockArm().dof == 6
    assert "shoulder_pan" not in Arm.joint_names  # the generic arm knows no robot's joints


# -- the error state -------------------------------------------------------------


def test_failed_activation_enters_the_error_state_and_recovers():
    arm = MockArm(MockArmConfig(limits=WORKSPACE, speed_scale=50.0))
    arm.configure()
    arm.faults.fail("activate", DeviceNotConnectedError("motor power lost"))
    with pytest.raises(DeviceNotConnectedError, match="motor power"):
        arm.activate()
    assert arm.state is LifecycleState.ERROR and arm.in_error
    assert "motor power" in str(arm.last_error)
    with pytest.raises(DeviceStateError, match="recover"):
        arm.move_joints((0.1,) * 6)
    with pytest.raises(DeviceStateError, match="recover"):
        arm.get_state()
    with pytest.raises(DeviceStateError, match="recover"):
        arm.activate()
    arm.stop()  # stopping is always allowed
    arm.recover()
    assert arm.state is LifecycleState.UNCONFIGURED and arm.last_error is None
    arm.configure().activate()
    arm.move_joints((0.1,) * 6)
    assert arm.get_state().joints == pytest.approx((0.1,) * 6)
    arm.shutdown()


def test_failed_configure_stays_unconfigured_and_can_retry():
    cam = MockCamera()
    cam.faults.fail("configure", DeviceNotConnectedError("unplugged"))
    with pytest.raises(DeviceNotConnectedError):
        cam.configure()
    assert cam.state is LifecycleState.UNCONFIGURED
    cam.configure()
    assert cam.state is LifecycleState.INACTIVE
    cam.shutdown()


def test_recovery_that_fails_stays_in_error_and_shutdown_still_finalizes():
    base = MockBase(MockBaseConfig(locations=PLACES))
    base.configure()
    base.faults.fail("activate", RuntimeError("brake stuck"))
    with pytest.raises(RuntimeError):
        base.activate()
    base.faults.fail("cleanup", RuntimeError("still stuck"))
    with pytest.raises(RuntimeError, match="still stuck"):
        base.recover()
    assert base.state is LifecycleState.ERROR
    with pytest.raises(DeviceStateError, match="error state"):
        MockBase().recover()
    base.shutdown()
    assert base.state is LifecycleState.FINALIZED


def test_a_raising_stop_in_the_error_state_is_not_raised():
    arm = MockArm()
    arm.configure()
    arm.faults.fail("activate", RuntimeError("x"))
    with pytest.raises(RuntimeError):
        arm.activate()
    arm.faults.fail("stop", ConnectionError("link down"))
    arm.stop()


# -- moves return what was sent --------------------------------------------------


def test_joint_moves_are_clipped_and_return_what_was_sent():
    limits = ArmLimits(workspace=Box(min=(-1, -1, 0), max=(1, 1, 1)), max_joint_step=0.2)
    with MockArm(MockArmConfig(limits=limits, speed_scale=50.0)) as arm:
        sent = arm.move_joints((1.0, -0.1, 0.0, 0.0, 0.0, 0.0), speed=0.8)
        assert sent.clipped and sent.joints == pytest.approx((0.2, -0.1, 0.0, 0.0, 0.0, 0.0))
        assert sent.speed == 0.8
        assert arm.get_state().joints == pytest.approx(sent.joints)
        assert arm.commands[-1] == ("joints", sent.joints, 0.8)
        default = arm.move_joints((0.3, -0.1, 0, 0, 0, 0))
        assert not default.clipped and default.speed == arm.config.default_joint_speed
        target = Pose(x=0.4, y=0.1, z=0.3, rx=3.14159)
        linear = arm.move_linear(target)
        assert linear.pose == target and linear.speed == arm.config.default_tcp_speed


def test_gripper_moves_return_the_command_and_state_tells_holding():
    with MockGripper(MockGripperConfig(speed_scale=20.0, object_width=0.03)) as g:
        assert g.open() == GripperCommand(width=g.config.max_width, force=g.config.default_force)
        sent = g.close(force=100)
        assert sent == GripperCommand(width=0.0, force=100.0)
        state = g.get_state()
        assert state.holding and state.width == pytest.approx(0.03)
        g.object_width = None
        g.open()
        g.close()
        assert not g.get_state().holding


# -- the mocks' own knobs ---------------------------------------------------------


def test_mock_latency_delays_the_start_of_motion():
    with MockArm(MockArmConfig(latency=0.3, speed_scale=100.0)) as arm:
        arm.move_joints((0.5,) + (0.0,) * 5, wait=False)
        time.sleep(0.1)
        assert arm.get_state().joints[0] == 0.0 and arm.get_state().moving
        arm.wait_until_stopped(5.0)
        assert arm.get_state().joints[0] == pytest.approx(0.5)


def test_mock_base_stall_reads_as_blocked():
    with MockBase(MockBaseConfig(locations=PLACES, speed_scale=20.0)) as base:
        base.faults.stall_at(0.5)
        state = base.go_to("entrance", timeout=10)
        assert state.status is NavStatus.BLOCKED and state.location is None
        assert state.pose.distance_to(PLACES["entrance"]) == pytest.approx(PLACES["entrance"].distance_to(
            PLACES["dock"]) / 2, rel=0.05)
        assert base.go_to("entrance", timeout=10).status is NavStatus.ARRIVED


def test_mock_camera_paints_blobs_and_faults_on_read():
    with MockCamera(MockCameraConfig(width=32, height=24)) as cam:
        cam.blobs["cup"] = (4, 2, 8, 6, (200, 10, 10))
        img = cam.read().image
        assert tuple(img[3, 5]) == (200, 10, 10) and tuple(img[20, 20]) == (40, 40, 40)
        cam.faults.fail("read", ConnectionError("usb reset"))
        with pytest.raises(ConnectionError):
            cam.read()
        cam.read()
