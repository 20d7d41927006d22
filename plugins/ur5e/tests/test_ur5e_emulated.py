"""UR5eArm over the real ur_rtde client against the controller emulator
(``omniact-ursim``): the HAL arm contract, and the safety behaviour a real
controller shows (protective stop, e-stop, collisions, silent peers)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time

import pytest

pytest.importorskip("rtde_control")
pytest.importorskip("numpy")

from omniact_sdk.hal import DeviceFaultError
from omniact_sdk.testing.hal_contract import ArmContract

from omniact_ur5e.arm import UR5eArm, UR5eConfig

HOME = (0.0, -1.9, 1.9, -1.571, -1.571, 0.0)
FAR = (0.6, -1.5, 1.5, -1.571, -1.571, 0.0)
BOX = {"workspace": {"min": (-1.0, -1.0, -0.2), "max": (1.0, 1.0, 1.2)}}


def make_arm(sim, **config) -> UR5eArm:
    config.setdefault("limits", BOX)
    return UR5eArm(UR5eConfig(host=sim.host, connect_timeout=2.0, move_timeout=20.0, **config), name="ur5e")


@pytest.fixture
def arm(ursim):
    a = make_arm(ursim)
    a.configure()
    a.activate()
    yield a
    a.shutdown()


class TestUR5eOverRTDE(ArmContract):
    @pytest.fixture
    def make_device(self, shared_ursim):
        shared_ursim.control("set_q", q=list(HOME))
        return lambda: make_arm(shared_ursim)

    @pytest.fixture
    def far_joint_target(self):
        return FAR


def _move_in_thread(fn):
    errors: list[BaseException] = []

    def run():
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - the test reads it
            errors.append(exc)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t, errors


def _wait_moving(sim, timeout=5.0):
    end = time.monotonic() + timeout
    while not sim.state()["moving"]:
        assert time.monotonic() < end, "the arm never started"
        time.sleep(0.01)


def test_protective_stop_mid_move_is_a_fault_and_recover_resumes(ursim, arm):
    t, errors = _move_in_thread(lambda: arm.move_joints(FAR, speed=0.3))
    _wait_moving(ursim)
    ursim.control("protective_stop", reason="C153: collision detected (test)")
    t.join(15)
    assert not t.is_alive()
    assert errors and isinstance(errors[0], DeviceFaultError), errors
    assert "protective stop" in str(errors[0])
    safety = arm.safety()
    assert safety.protective_stopped and safety.safety_mode == 3
    assert max(abs(a - b) for a, b in zip(arm.get_state().joints, FAR)) > 0.05  # it did stop short
    arm.recover()
    assert arm.safety().normal
    arm.move_joints(HOME, speed=1.0)
    assert arm.get_state().joints == pytest.approx(HOME, abs=0.01)


def test_a_move_refused_by_the_controller_raises(ursim, arm):
    # ur_rtde's moveJ returns False while the robot is protective stopped.
    ursim.control("protective_stop")
    with pytest.raises(DeviceFaultError, match="protective stop"):
        arm.move_joints(FAR)
    assert ursim.state()["q"] == pytest.approx(HOME, abs=1e-6)


def test_collision_with_the_table_is_a_protective_stop(make_ursim):
    sim = make_ursim("--floor-z", "0.05")
    with make_arm(sim) as arm:
        pose = arm.get_state().tcp_pose
        with pytest.raises(DeviceFaultError, match="protective stop"):
            arm.move_linear(pose.model_copy(update={"z": -0.1}), speed=0.25)
        assert "C153" in sim.state()["stop_reason"]
        assert arm.get_state().tcp_pose.z > 0.0


def test_emergency_stop_needs_release_before_recover(ursim, arm):
    t, errors = _move_in_thread(lambda: arm.move_joints(FAR, speed=0.3))
    _wait_moving(ursim)
    ursim.control("estop")
    t.join(15)
    assert errors and isinstance(errors[0], DeviceFaultError) and "emergency" in str(errors[0])
    assert arm.safety().emergency_stopped
    with pytest.raises(DeviceFaultError, match="emergency stop still active"):
        arm.recover()
    ursim.control("release_estop")
    arm.recover()
    assert arm.safety().normal
    arm.move_joints(HOME)


def test_tcp_and_payload_are_sent(ursim):
    with make_arm(ursim, tcp=(0.0, 0.0, 0.15, 0.0, 0.0, 0.0), payload=0.925, payload_cog=(0.0, 0.0, 0.06)) as arm:
        state = ursim.state()
        assert state["tcp_offset"] == pytest.approx([0, 0, 0.15, 0, 0, 0], abs=1e-9)
        assert state["payload"] == pytest.approx(0.925)
        # what the controller reports as the TCP is the fingertip point
        assert arm.get_state().tcp_pose.z == pytest.approx(arm.forward_kinematics(HOME).z, abs=1e-4)


def test_stop_decelerates_firmly(ursim):
    arm = make_arm(ursim, joint_acceleration=4.0)
    arm.configure()
    arm.activate()
    t, errors = _move_in_thread(lambda: arm.move_joints((1.6,) + FAR[1:], speed=1.0))
    end = time.monotonic() + 5
    while max(abs(v) for v in ursim.state()["qd"]) < 0.95:  # cruising at 1 rad/s
        assert time.monotonic() < end
        time.sleep(0.005)
    at_stop = arm.get_state().joints
    arm.stop()
    t.join(5)
    arm.wait_until_stopped(2.0)
    coast = max(abs(a - b) for a, b in zip(arm.get_state().joints, at_stop))
    # 1 rad/s at 10 rad/s^2 is 0.05 rad; the old 2 rad/s^2 coasted 0.25 rad
    arm.shutdown()
    assert coast < 0.125, coast
    assert not errors


def test_stop_from_another_thread_does_not_race_the_move_handshake(ursim, arm):
    """ur_rtde's sendCommand has no lock: a stopJ written while a moveJ handshake
    is in flight can be overwritten in input_int_register_0 and never run, though
    stopJ returns True. Every stop() must reach the controller."""
    n = 30
    before = ursim.state()["commands"].get("34", 0)
    done = {"moves": 0, "stops": 0}

    def mover():
        for i in range(n):
            arm.move_joints(FAR if i % 2 else HOME, speed=1.0, wait=False)
            done["moves"] += 1

    def stopper():
        for _ in range(n):
            arm.stop()
            done["stops"] += 1

    threads = [threading.Thread(target=mover, daemon=True), threading.Thread(target=stopper, daemon=True)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert not any(t.is_alive() for t in threads), done
    assert done == {"moves": n, "stops": n}
    assert ursim.state()["commands"].get("34", 0) - before == n, "a stopJ was lost"
    arm.move_joints(HOME)  # the handshake is still in step
    assert arm.get_state().joints == pytest.approx(HOME, abs=0.01)


_HANG_PROBE = textwrap.dedent("""
    import sys
    from omniact_sdk.hal import DeviceNotConnectedError
    from omniact_ur5e.arm import UR5eArm, UR5eConfig
    arm = UR5eArm(UR5eConfig(host=sys.argv[1], connect_timeout=1.0), name="ur5e")
    try:
        arm.configure()
        arm.activate()
    except DeviceNotConnectedError as exc:
        print("REFUSED", exc)
    else:
        print("CONNECTED")
""")


@pytest.mark.parametrize("silent", ["rtde", "dashboard"])
def test_a_peer_that_goes_silent_does_not_hang_configure_or_activate(make_ursim, silent):
    """ur_rtde's constructors hold the GIL, so a hang would freeze the whole
    process: probe in a child process, which the test can kill."""
    sim = make_ursim("--silent", silent)
    try:
        out = subprocess.run([sys.executable, "-c", _HANG_PROBE, sim.host], capture_output=True, text=True,
                             timeout=30)
    except subprocess.TimeoutExpired:
        pytest.fail(f"configure()/activate() hung on a silent {silent} server")
    assert "REFUSED" in out.stdout, out.stdout + out.stderr
    assert "did not answer" in out.stdout or "no RTDE answer" in out.stdout


@pytest.mark.sim
def test_a_mujoco_collision_with_the_desk_is_a_protective_stop(make_ursim):
    pytest.importorskip("omniact_sim_mujoco")
    import math

    from omniact_sdk.hal import Pose

    sim = make_ursim("--world", "tabletop")
    config = dict(tcp=(0.0, 0.0, 0.145, 0.0, 0.0, 0.0), limits={"workspace": {"min": (-1, -1, -0.3), "max": (1, 1, 1)}})
    with make_arm(sim, **config) as arm:
        arm.move_linear(Pose(x=-0.3, y=-0.15, z=0.15, rx=math.pi, ry=0.0, rz=0.0), speed=0.25)
        with pytest.raises(DeviceFaultError, match="protective stop"):
            arm.move_linear(Pose(x=-0.3, y=-0.15, z=-0.2, rx=math.pi, ry=0.0, rz=0.0), speed=0.25)
        reason = sim.state()["stop_reason"]
        assert reason.startswith("C153: collision"), reason
        arm.recover()
        arm.move_linear(Pose(x=-0.3, y=-0.15, z=0.15, rx=math.pi, ry=0.0, rz=0.0), speed=0.25)  # back out
