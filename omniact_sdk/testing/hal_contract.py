"""Contract tests any HAL driver can run against its own device class.

Subclass the contract for your interface in a test module and provide the
``make_device`` fixture: a zero-argument callable that builds a fresh,
*unconfigured* device (the contract shuts every device it makes down)::

    from omniact_sdk.testing.hal_contract import ArmContract

    class TestMyArm(ArmContract):
        @pytest.fixture
        def make_device(self):
            return lambda: MyArm(MyArmConfig(host="127.0.0.1"))

        @pytest.fixture
        def far_joint_target(self):
            return (0.5, -1.2, 1.0, -1.4, -1.57, 0.0)

The checks: lifecycle transitions and refusals in the wrong state, context
manager, description while disconnected, safety limits refused with
``SafetyLimitError`` before the driver moves, moves returning what was sent,
and ``stop`` during a move. Grippers also: ``wait=False`` returning a move in
progress, and ``holding`` (an object between the fingers comes from the
optional ``make_device_with_object`` fixture).
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any, Callable, Iterator, Optional

import pytest

from ..hal import (
    Arm,
    Camera,
    Device,
    DeviceNotConnectedError,
    DeviceStateError,
    Gripper,
    GripperCommand,
    JointCommand,
    LifecycleState,
    MobileBase,
    NavStatus,
    Pose,
    SafetyLimitError,
)

__all__ = ["ArmContract", "CameraContract", "DeviceContract", "GripperContract", "MobileBaseContract"]


class DeviceContract:
    """Lifecycle checks shared by every interface."""

    interface: type[Device] = Device

    @pytest.fixture
    def make_device(self) -> Callable[[], Device]:  # pragma: no cover - must be overridden
        raise NotImplementedError("provide a make_device fixture returning a callable that builds the device")

    @pytest.fixture
    def new_device(self, make_device: Callable[[], Device]) -> Iterator[Callable[[], Device]]:
        made: list[Device] = []

        def factory() -> Device:
            dev = make_device()
            made.append(dev)
            return dev

        yield factory
        for dev in made:
            dev.shutdown()

    @pytest.fixture
    def device(self, new_device: Callable[[], Device]) -> Device:
        return new_device()

    @pytest.fixture
    def active(self, device: Device) -> Device:
        device.configure()
        device.activate()
        return device

    # -- lifecycle ----------------------------------------------------------
    def test_implements_interface(self, device: Device) -> None:
        assert isinstance(device, self.interface)
        assert device.state is LifecycleState.UNCONFIGURED

    def test_full_lifecycle(self, device: Device) -> None:
        device.configure()
        assert device.state is LifecycleState.INACTIVE
        device.activate()
        assert device.state is LifecycleState.ACTIVE
        device.deactivate()
        assert device.state is LifecycleState.INACTIVE
        device.cleanup()
        assert device.state is LifecycleState.UNCONFIGURED
        device.configure()
        device.shutdown()
        assert device.state is LifecycleState.FINALIZED
        device.shutdown()  # idempotent

    def test_invalid_transitions_raise(self, device: Device) -> None:
        with pytest.raises(DeviceStateError):
            device.activate()
        with pytest.raises(DeviceStateError):
            device.deactivate()
        device.configure()
        device.configure()  # a transition to the current state is a no-op
        device.shutdown()
        with pytest.raises(DeviceStateError):
            device.configure()

    def test_context_manager_activates_and_finalizes(self, device: Device) -> None:
        with device as dev:
            assert dev.state is LifecycleState.ACTIVE
        assert device.state is LifecycleState.FINALIZED

    def test_context_manager_finalizes_on_error(self, device: Device) -> None:
        with pytest.raises(ZeroDivisionError):
            with device:
                1 / 0
        assert device.state is LifecycleState.FINALIZED

    def test_describes_itself_while_disconnected(self, device: Device) -> None:
        features = device.observation_features
        assert isinstance(features, dict)
        assert device.state is LifecycleState.UNCONFIGURED


def _run_in_thread(fn: Callable[[], Any]) -> tuple[threading.Thread, list[BaseException]]:
    errors: list[BaseException] = []

    def target() -> None:
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - surfaced to the test
            errors.append(exc)

    t = threading.Thread(target=target, daemon=True)
    t.start()
    return t, errors


class ArmContract(DeviceContract):
    interface = Arm

    @pytest.fixture
    def far_joint_target(self) -> tuple[float, ...]:  # pragma: no cover - must be overridden
        raise NotImplementedError("provide far_joint_target: joints whose move takes >= 0.3 s")

    def test_commands_refused_unless_active(self, device: Arm, far_joint_target: tuple[float, ...]) -> None:
        with pytest.raises(DeviceNotConnectedError):
            device.move_joints(far_joint_target)
        device.configure()
        with pytest.raises(DeviceStateError):
            device.move_joints(far_joint_target)
        device.get_state()  # state is readable while inactive

    def test_state_has_all_joints(self, active: Arm) -> None:
        state = active.get_state()
        assert len(state.joints) == active.dof
        assert all(math.isfinite(v) for v in state.joints)

    def test_pose_outside_workspace_is_refused(self, active: Arm) -> None:
        before = active.get_state().joints
        box = active.config.limits.workspace
        outside = Pose(x=box.max[0] + 0.5, y=0.0, z=box.max[2] + 0.5)
        with pytest.raises(SafetyLimitError, match="workspace"):
            active.move_linear(outside)
        assert active.get_state().joints == pytest.approx(before, abs=1e-6)

    def test_speed_above_limit_is_refused(self, active: Arm, far_joint_target: tuple[float, ...]) -> None:
        limit = active.config.limits.max_joint_speed
        with pytest.raises(SafetyLimitError, match="speed"):
            active.move_joints(far_joint_target, speed=limit * 2)
        with pytest.raises(SafetyLimitError):
            active.move_joints(far_joint_target, speed=-1.0)

    def test_joint_limits_and_arity_are_refused(self, active: Arm) -> None:
        lo, hi = active.joint_limits[0]
        with pytest.raises(SafetyLimitError):
            active.move_joints([hi + 1.0] + [0.0] * (active.dof - 1))
        with pytest.raises(SafetyLimitError):
            active.move_joints([0.0] * (active.dof + 1))
        with pytest.raises(SafetyLimitError):
            active.move_joints([float("nan")] * active.dof)

    def test_move_returns_what_was_sent(self, active: Arm, far_joint_target: tuple[float, ...]) -> None:
        sent = active.move_joints(far_joint_target, wait=True)
        assert isinstance(sent, JointCommand)
        if not sent.clipped:
            assert sent.joints == pytest.approx(far_joint_target, abs=1e-6)
        assert sent.speed == active.config.default_joint_speed

    def test_move_reaches_target(self, active: Arm, far_joint_target: tuple[float, ...]) -> None:
        active.move_joints(far_joint_target, wait=True)
        assert active.get_state().joints == pytest.approx(far_joint_target, abs=0.02)
        assert not active.get_state().moving

    def test_stop_during_move(self, active: Arm, far_joint_target: tuple[float, ...]) -> None:
        start = active.get_state().joints
        t, errors = _run_in_thread(lambda: active.move_joints(far_joint_target, wait=True))
        time.sleep(0.1)
        active.stop()
        t.join(timeout=5.0)
        assert not t.is_alive(), "a blocked move must return after stop()"
        assert not errors or not isinstance(errors[0], SafetyLimitError)
        active.wait_until_stopped(2.0)
        end = active.get_state().joints
        travelled = max(abs(a - b) for a, b in zip(end, start))
        remaining = max(abs(a - b) for a, b in zip(end, far_joint_target))
        assert remaining > 0.02, "stop() came too late to matter: the arm reached the target"
        assert travelled > 1e-4, "the arm never started moving, so stop() was not tested"

    def test_stop_is_safe_in_every_state(self, device: Arm) -> None:
        device.stop()
        device.configure()
        device.stop()
        device.shutdown()
        device.stop()


class GripperContract(DeviceContract):
    interface = Gripper

    def test_commands_refused_unless_active(self, device: Gripper) -> None:
        with pytest.raises(DeviceNotConnectedError):
            device.open()
        device.configure()
        with pytest.raises(DeviceStateError):
            device.close()
        device.get_state()

    def test_open_and_close(self, active: Gripper) -> None:
        opened = active.open(wait=True)
        assert opened.width == pytest.approx(active.config.max_width, abs=0.01)
        closed = active.close(wait=True)
        assert closed.width < opened.width

    def test_moves_return_the_command_sent(self, active: Gripper) -> None:
        width = active.config.max_width / 2
        sent = active.move_to(width, wait=True)
        assert isinstance(sent, GripperCommand)
        # a driver may quantise (a Robotiq has 256 steps), not move elsewhere
        assert sent.width == pytest.approx(width, abs=active.config.max_width / 100)
        assert active.config.min_force <= sent.force <= active.config.max_force

    def test_limits_are_refused(self, active: Gripper) -> None:
        with pytest.raises(SafetyLimitError):
            active.move_to(active.config.max_width * 2)
        with pytest.raises(SafetyLimitError):
            active.close(force=active.config.max_force * 2)

    def test_stop_is_safe_in_every_state(self, device: Gripper) -> None:
        device.stop()
        device.configure()
        device.stop()

    # -- motion, wait=False and holding --------------------------------------------
    @pytest.fixture
    def make_device_with_object(self) -> Optional[Callable[[], Gripper]]:
        """Override: a callable building a fresh, unconfigured gripper with an
        object between its fingers, narrower than fully open. None skips the
        holding-an-object check."""
        return None

    @staticmethod
    def _until_idle(gripper: Gripper, timeout: float = 10.0) -> Any:
        end = time.monotonic() + timeout
        state = gripper.get_state()
        while state.moving and time.monotonic() < end:
            time.sleep(0.005)
            state = gripper.get_state()
        assert not state.moving, f"the fingers still move {timeout} s after the move"
        return state

    def test_wait_false_returns_a_move_in_progress(self, active: Gripper) -> None:
        opened = active.open(wait=True)
        sent = active.close(wait=False)
        assert isinstance(sent, GripperCommand)
        first = active.get_state()
        # Right after a move is accepted the driver must not report the fingers idle where they were.
        assert first.moving or first.width < opened.width - 0.002, f"close(wait=False) then {first}"
        closed = self._until_idle(active)
        assert closed.width < opened.width

    def test_stop_during_move(self, active: Gripper) -> None:
        active.open(wait=True)
        active.close(wait=True)
        closed_width = active.get_state().width
        active.open(wait=True)
        t, errors = _run_in_thread(lambda: active.close(wait=True))
        end = time.monotonic() + 5.0
        while not active.get_state().moving and t.is_alive() and time.monotonic() < end:
            time.sleep(0.001)
        active.stop()
        t.join(timeout=5.0)
        assert not t.is_alive(), "a blocked move must return after stop()"
        assert not errors or not isinstance(errors[0], SafetyLimitError)
        stopped = self._until_idle(active)
        assert stopped.width > closed_width + 0.002, "stop() did not stop the fingers short of closed"
        active.close(wait=True)  # a stop is not a latch: the next move runs
        assert self._until_idle(active).width < stopped.width

    def test_closing_on_nothing_is_not_holding(self, active: Gripper) -> None:
        active.open(wait=True)
        active.close(wait=True)
        assert active.get_state().holding in (False, None)

    def test_holding_an_object(self, make_device_with_object: Optional[Callable[[], Gripper]],
                               new_device: Callable[[], Device]) -> None:
        if make_device_with_object is None:
            pytest.skip("this driver's tests provide no gripper with an object (make_device_with_object)")
        gripper = make_device_with_object()
        try:
            gripper.configure()
            gripper.activate()
            gripper.open(wait=True)
            gripper.close(wait=True)
            state = gripper.get_state()
            assert state.holding is True, state
            assert 0.0 < state.width < gripper.config.max_width
            assert not state.moving
            gripper.open(wait=True)
            assert gripper.get_state().holding in (False, None)
        finally:
            gripper.shutdown()


class MobileBaseContract(DeviceContract):
    interface = MobileBase

    def _far_place(self, base: MobileBase) -> str:
        here = base.status().pose
        places = base.allowed_locations()
        assert places, "the contract needs at least one allowed location in the config"
        return max(places, key=lambda n: base.config.locations[n].distance_to(here))

    def test_commands_refused_unless_active(self, device: MobileBase) -> None:
        place = device.allowed_locations()[0]
        with pytest.raises(DeviceNotConnectedError):
            device.go_to(place)
        device.configure()
        with pytest.raises(DeviceStateError):
            device.go_to(place)
        device.status()

    def test_lists_places_while_disconnected(self, device: MobileBase) -> None:
        assert device.allowed_locations()
        assert "locations" in device.observation_features

    def test_unknown_place_is_refused(self, active: MobileBase) -> None:
        with pytest.raises(LookupError, match="unknown place"):
            active.go_to("the moon")

    def test_go_to_arrives(self, active: MobileBase) -> None:
        place = self._far_place(active)
        state = active.go_to(place, wait=True, timeout=120)
        assert state.status is NavStatus.ARRIVED, state.message
        assert state.location == place

    def test_cancel_during_move(self, active: MobileBase) -> None:
        place = self._far_place(active)
        active.go_to(place, wait=False)
        time.sleep(0.05)
        active.cancel()
        state = active.wait(timeout=5.0)
        assert state.status is NavStatus.CANCELLED
        assert state.location != place

    def test_cancel_is_safe_in_every_state(self, device: MobileBase) -> None:
        device.cancel()
        device.configure()
        device.cancel()


class CameraContract(DeviceContract):
    interface = Camera

    def test_read_needs_connection(self, device: Camera) -> None:
        with pytest.raises(DeviceNotConnectedError):
            device.read()

    def test_frames_are_rgb_and_timestamped(self, active: Camera) -> None:
        first = active.read()
        second = active.read()
        h, w = active.config.height, active.config.width
        assert first.image.shape == (h, w, 3)
        assert str(first.image.dtype) == "uint8"
        assert second.timestamp >= first.timestamp
        assert second.seq > first.seq
        assert first.camera
