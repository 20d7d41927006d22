"""The controller emulator itself, spoken to by the real ur_rtde clients and
raw sockets: RTDE types and safety words, the dashboard's answers, the URCap
socket's acknowledgement lag and fault codes."""

from __future__ import annotations

import socket
import time

import pytest

pytest.importorskip("rtde_receive")
pytest.importorskip("numpy")


def _urcap(sim):
    sock = socket.create_connection((sim.host, sim.ports["urcap"]), timeout=2)
    f = sock.makefile("rb")

    def ask(line: str) -> str:
        sock.sendall(line.encode() + b"\n")
        return f.readline().decode().strip()

    return sock, ask


def test_receive_interface_reads_state_and_safety(shared_ursim):
    import rtde_receive

    r = rtde_receive.RTDEReceiveInterface(shared_ursim.host)
    try:
        assert len(r.getActualQ()) == 6
        assert r.getSafetyMode() == 1 and r.getRobotMode() == 7
        assert not r.isProtectiveStopped() and not r.isEmergencyStopped()
        assert len(r.getActualTCPPose()) == 6
    finally:
        r.disconnect()


def test_dashboard_answers_like_polyscope(shared_ursim):
    import dashboard_client

    db = dashboard_client.DashboardClient(shared_ursim.host)
    db.connect()
    try:
        assert db.polyscopeVersion().startswith("5.")  # ur_rtde parses "URSoftware 5.x.y.z (date)"
        assert "RUNNING" in db.robotmode()
        assert "NORMAL" in db.safetystatus()
        assert db.isInRemoteControl()
    finally:
        db.disconnect()


def test_protective_stop_unlocks_only_after_the_hold_time(make_ursim):
    import dashboard_client

    sim = make_ursim("--unlock-delay", "30")
    sim.control("protective_stop")
    db = dashboard_client.DashboardClient(sim.host)
    db.connect()
    try:
        with pytest.raises(RuntimeError, match="Cannot unlock protective stop until"):
            db.unlockProtectiveStop()
        assert sim.state()["safety_mode"] == 3
        sim.control("options", values={"unlock_delay": 0.0})
        db.unlockProtectiveStop()
        assert sim.state()["safety_mode"] == 1
    finally:
        db.disconnect()


def test_urcap_echo_follows_a_position_request_only_after_the_ack_lag(make_ursim):
    sim = make_ursim("--ack-lag", "0.3")
    sock, ask = _urcap(sim)
    with sock:
        assert ask("SET ACT 1") == "ack"
        while ask("GET STA") != "STA 3":
            time.sleep(0.02)
        assert ask("SET GTO 1") == "ack"
        assert ask("SET POS 255 SPE 255 FOR 100") == "ack"
        # the request is taken, but the gripper has not acknowledged it yet
        assert ask("GET PRE") == "PRE 0"
        assert ask("GET OBJ") in ("OBJ 0", "OBJ 3")
        while ask("GET PRE") != "PRE 255":
            time.sleep(0.02)
        while ask("GET OBJ") == "OBJ 0":
            time.sleep(0.02)
        assert ask("GET OBJ") == "OBJ 3"  # nothing between the fingers
        assert int(ask("GET POS").split()[1]) > 200  # a real 2F-85 stops short of 255


def test_urcap_fault_codes(ursim):
    sock, ask = _urcap(ursim)
    with sock:
        assert ask("SET GTO 1") == "ack"
        assert ask("GET FLT") == "FLT 7"  # activation bit must be set first
        assert ask("SET ACT 1") == "ack"
        assert ask("GET FLT") == "FLT 0"  # an activation request clears it
        assert ask("GET FOO") == "?"
        ursim.control("gripper_fault", code=14)
        assert ask("GET FLT") == "FLT 14"  # overcurrent
        assert ask("SET ACT 0") == "ack" and ask("SET ACT 1") == "ack"  # reset and reactivate
        assert ask("GET FLT") == "FLT 0"


class TestRobotiqOverTheEmulatedURCap:
    """Today's Robotiq driver against the emulator's URCap server (with its real
    acknowledgement lag): the HAL gripper contract's checks that do not depend on
    close() waiting for the acknowledgement."""

    @pytest.fixture
    def gripper(self, shared_ursim):
        from omniact_ur5e.robotiq import Robotiq2F85, Robotiq2F85Config

        g = Robotiq2F85(Robotiq2F85Config(host=shared_ursim.host, port=shared_ursim.ports["urcap"]), name="gripper")
        g.configure()
        g.activate()
        yield g
        g.shutdown()

    def test_open_close_reach_the_fingers(self, gripper, shared_ursim):
        gripper.close()
        end = time.monotonic() + 5
        while shared_ursim.state()["gripper"]["OBJ"] != 3 or shared_ursim.state()["gripper"]["PRE"] != 255:
            assert time.monotonic() < end
            time.sleep(0.02)
        assert shared_ursim.state()["gripper"]["width"] < 0.005
        gripper.open()
        end = time.monotonic() + 5
        while shared_ursim.state()["gripper"]["OBJ"] != 3 or shared_ursim.state()["gripper"]["PRE"] != 0:
            assert time.monotonic() < end
            time.sleep(0.02)
        assert gripper.get_state().width > 0.08
