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

    @staticmethod
    def _settle(sim, requested: int) -> dict:
        end = time.monotonic() + 5
        while True:
            regs = sim.state()["gripper"]  # one snapshot: OBJ and PRE of the same moment
            if regs["PRE"] == requested and regs["OBJ"] != 0:
                return regs
            assert time.monotonic() < end, regs
            time.sleep(0.02)

    def test_open_close_reach_the_fingers(self, gripper, shared_ursim):
        gripper.close()
        regs = self._settle(shared_ursim, 255)
        assert regs["OBJ"] == 3 and regs["width"] < 0.005, regs
        gripper.open()
        regs = self._settle(shared_ursim, 0)
        assert regs["OBJ"] == 3
        assert gripper.get_state().width > 0.08


def test_control_script_commands_over_ur_rtde(ursim):
    """movej, movel, speedl, servoj, stopl, stopj, setTcp, setPayload, protective
    stop and stop script, each through the real RTDEControlInterface."""
    import rtde_control
    import rtde_receive

    c = rtde_control.RTDEControlInterface(ursim.host)
    r = rtde_receive.RTDEReceiveInterface(ursim.host)
    try:
        home = r.getActualQ()
        assert c.setTcp([0.0, 0.0, 0.1, 0.0, 0.0, 0.0]) and c.setPayload(0.5, [0.0, 0.0, 0.05])
        assert ursim.state()["tcp_offset"][2] == pytest.approx(0.1) and ursim.state()["payload"] == 0.5
        assert c.moveJ([home[0] + 0.2] + home[1:], 1.0, 2.0)
        assert r.getActualQ()[0] == pytest.approx(home[0] + 0.2, abs=1e-3)
        pose = r.getActualTCPPose()
        assert c.moveL([pose[0], pose[1], pose[2] - 0.05] + pose[3:], 0.2, 1.0)
        assert r.getActualTCPPose()[2] == pytest.approx(pose[2] - 0.05, abs=1e-3)
        before = r.getActualTCPPose()
        c.speedL([0.05, 0.0, 0.0, 0.0, 0.0, 0.0], 0.5, 0.0)
        time.sleep(0.3)
        c.stopL(2.0)
        assert r.getActualTCPPose()[0] > before[0] + 0.005  # it went along +x of the base
        q = r.getActualQ()
        for i in range(50):
            c.servoJ([q[0] - 0.002 * i] + q[1:], 0.5, 0.5, 0.002, 0.1, 300)
            time.sleep(0.002)
        c.servoStop()
        assert r.getActualQ()[0] < q[0] - 0.02
        assert c.moveJ(home, 1.0, 2.0, True)
        c.stopJ(5.0)
        c.triggerProtectiveStop()  # False: the stop ends the script before it can answer "done"
        end = time.monotonic() + 2
        while not r.isProtectiveStopped():
            assert time.monotonic() < end
            time.sleep(0.01)
        assert r.getSafetyMode() == 3
        assert not c.moveJ(home, 1.0, 2.0)  # refused while protective stopped
    finally:
        c.disconnect()
        r.disconnect()
