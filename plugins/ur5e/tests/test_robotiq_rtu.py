"""The Robotiq 2F-85 over Modbus RTU on a real serial line: the driver opens
a pseudo-terminal by path with pyserial, and a peer on the other end frames,
CRC-checks and answers real Modbus RTU requests over simulated fingers (ack
lag, an object that stops them, faults). Link faults: corrupt CRC, a silent
peer, a reply cut by a gap, unplug and replug."""

from __future__ import annotations

import os

import pytest

from omniact_sdk.hal import DeviceNotConnectedError, DeviceTimeoutError, LifecycleState
from omniact_sdk.testing.hal_contract import GripperContract

from omniact_ur5e.robotiq import GripperFaultError, Robotiq2F85Rtu, Robotiq2F85RtuConfig
from omniact_ur5e.robotiq import modbus

pytest.importorskip("serial", reason="the RTU tests need pyserial (omniact-ur5e[rtu])")


def rtu_gripper(peer, **config) -> Robotiq2F85Rtu:
    return Robotiq2F85Rtu(Robotiq2F85RtuConfig(port=peer.path, **config), name="gripper")


class TestRobotiqOverModbusRtu(GripperContract):
    @pytest.fixture
    def make_device(self, make_rtu_peer):
        peer = make_rtu_peer()
        return lambda: rtu_gripper(peer)

    @pytest.fixture
    def make_device_with_object(self, make_rtu_peer, make_fingers):
        peer = make_rtu_peer(make_fingers(object_at=150))
        return lambda: rtu_gripper(peer)


# -- the frames ------------------------------------------------------------------


def test_crc_matches_the_manuals_example_frames():
    # Robotiq 2F-85 manual, Modbus RTU example: activation request, close at full speed and force, status read.
    assert modbus.write_multiple_registers(9, 0x03E8, bytes(6)).hex(" ") == "09 10 03 e8 00 03 06 00 00 00 00 00 00 73 30"
    assert (modbus.write_multiple_registers(9, 0x03E8, bytes.fromhex("090000ffffff")).hex(" ")
            == "09 10 03 e8 00 03 06 09 00 00 ff ff ff 42 29")
    assert modbus.read_input_registers(9, 0x07D0, 3).hex(" ") == "09 04 07 d0 00 03 b1 ce"


def test_the_driver_sends_real_frames_over_the_pty(make_rtu_peer):
    peer = make_rtu_peer()
    assert os.path.realpath(peer.path).startswith("/dev/pts/")
    with rtu_gripper(peer, max_force=235.0) as g:
        g.open()
        g.close(force=235.0)
    frames = [f.hex(" ") for f in peer.frames]
    assert "09 10 03 e8 00 03 06 09 00 00 ff ff ff 42 29" in frames  # the manual's close request, byte for byte
    assert "09 04 07 d0 00 03 b1 ce" in frames
    assert peer.bad_frames == 0


def test_frame_parsing_rejects_what_is_not_the_answer():
    good = modbus.with_crc(bytes.fromhex("09 04 06 b9 00 00 96 96 00"))
    assert modbus.parse_read_reply(good, 9, 3) == bytes.fromhex("b9 00 00 96 96 00")
    with pytest.raises(modbus.FrameError, match="CRC"):
        modbus.parse_read_reply(good[:-1] + bytes((good[-1] ^ 1,)), 9, 3)
    with pytest.raises(modbus.FrameError, match="slave 9"):
        modbus.parse_read_reply(modbus.with_crc(bytes.fromhex("0a 04 06 b9 00 00 96 96 00")), 9, 3)
    with pytest.raises(modbus.ModbusExceptionError, match="illegal data address") as err:
        modbus.parse_read_reply(modbus.with_crc(bytes.fromhex("09 84 02")), 9, 3)
    assert err.value.code == 2


def test_the_peer_frames_by_silence_and_answers_what_it_cannot_do_with_an_exception(make_rtu_peer):
    import time

    import serial

    peer = make_rtu_peer()
    read = modbus.read_input_registers(9, 0x07D0, 3)
    with serial.Serial(peer.path, 115200, timeout=0.2) as port:
        port.write(read[:4])
        time.sleep(0.05)  # far more than t3.5 (1.75 ms): the slave sees two broken frames
        port.write(read[4:])
        assert port.read(11) == b""
        assert peer.bad_frames == 2
        port.write(modbus.with_crc(bytes.fromhex("09 06 03 e8 00 01")))  # function 6: a 2F-85 has no such thing
        reply = port.read(5)
        assert reply == modbus.with_crc(bytes.fromhex("09 86 01"))
        port.write(read)
        assert len(port.read(11)) == 11


# -- link faults -------------------------------------------------------------------


def test_a_corrupt_reply_is_retried(make_rtu_peer):
    peer = make_rtu_peer()
    with rtu_gripper(peer) as g:
        before = peer.requests
        peer.corrupt_replies(1)
        g.get_state()
        assert peer.requests - before == 2  # the bad reply, then the retry


def test_replies_that_always_fail_their_crc_are_a_clear_error(make_rtu_peer):
    peer = make_rtu_peer()
    with rtu_gripper(peer, retries=2) as g:
        peer.corrupt_replies(100)
        with pytest.raises(DeviceTimeoutError, match="CRC") as err:
            g.get_state()
        assert peer.path in str(err.value) and "3 tries" in str(err.value)
        peer.corrupt_replies(0)


def test_a_silent_peer_is_a_timeout_that_says_what_to_check(make_rtu_peer):
    peer = make_rtu_peer()
    peer.silent = True
    g = rtu_gripper(peer, timeout=0.05, retries=1)
    with pytest.raises(DeviceTimeoutError, match=r"no reply .* slave 9|slave 9.*no reply") as err:
        g.configure()
    assert "wiring" in str(err.value) and "slave id" in str(err.value)
    assert g.state is LifecycleState.UNCONFIGURED
    peer.silent = False
    g.configure()  # it answers again: configure can simply be retried
    g.shutdown()


def test_a_wrong_slave_id_gets_no_answer(make_rtu_peer):
    peer = make_rtu_peer()
    with pytest.raises(DeviceTimeoutError, match="slave 10"):
        rtu_gripper(peer, slave=10, timeout=0.05, retries=0).configure()


def test_a_reply_cut_by_a_long_gap_is_rejected_and_retried(make_rtu_peer):
    peer = make_rtu_peer()
    with rtu_gripper(peer) as g:
        before = peer.requests
        peer.break_next_reply(0.1)  # far past the inter-character timeout: the frame is broken
        assert g.get_state().width == pytest.approx(g.config.max_width, abs=0.002)
        assert peer.requests - before >= 2  # the broken reply was not taken: the request was repeated


def test_a_missing_port_is_a_connection_error(tmp_path):
    g = Robotiq2F85Rtu(Robotiq2F85RtuConfig(port=str(tmp_path / "ttyUSB9")))
    with pytest.raises(DeviceNotConnectedError, match="ttyUSB9"):
        g.configure()


def test_unplug_and_replug(make_rtu_peer):
    peer = make_rtu_peer()
    with rtu_gripper(peer) as g:
        g.open()
        old_tty = peer.tty
        peer.unplug()
        with pytest.raises(DeviceNotConnectedError, match="link lost|serial port"):
            g.get_state()
        with pytest.raises(DeviceNotConnectedError):  # still unplugged: reopening fails clearly
            g.get_state()
        peer.replug()
        assert g.get_state().width == pytest.approx(g.config.max_width, abs=0.002)
        g.close()
        assert g.get_state().width < 0.01
        assert peer.tty != old_tty or os.path.exists(old_tty)


# -- gripper faults -----------------------------------------------------------------


def test_a_fault_mid_grip_ends_the_move_with_the_fault(make_rtu_peer, make_fingers):
    fingers = make_fingers()
    peer = make_rtu_peer(fingers)
    with rtu_gripper(peer) as g:
        g.open()
        fingers.fault_at = (100, 0x0E)
        with pytest.raises(GripperFaultError, match="0x0E: overcurrent"):
            g.close()
        assert g.status().flt == 0x0E
        g.deactivate()
        g.activate()  # the reset clears it
        assert g.status().flt == 0
        g.close()
        assert not g.get_state().moving


def test_holding_the_object_with_the_ack_lag(make_rtu_peer, make_fingers):
    peer = make_rtu_peer(make_fingers(object_at=150, ack_lag=0.03))
    with rtu_gripper(peer) as g:
        g.open()
        g.close()
        st = g.get_state()
        assert st.holding is True and not st.moving
        assert g.status().current > 0  # the fingers squeeze


# -- the peer as one command ---------------------------------------------------------


def test_the_peer_runs_as_one_command(tmp_path):
    import signal
    import subprocess
    import sys

    link = tmp_path / "robotiq-2f85"
    proc = subprocess.Popen([sys.executable, "-m", "omniact_ur5e.robotiq.peer", "--link", str(link),
                             "--object-at", "150"], stdout=subprocess.PIPE, text=True)
    try:
        banner = proc.stdout.readline()
        assert str(link) in banner and "slave 9" in banner
        with Robotiq2F85Rtu(Robotiq2F85RtuConfig(port=str(link))) as g:
            g.close()
            assert g.get_state().holding is True
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            rc = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            rc = proc.wait()
    assert rc == 0
    assert not link.exists()  # the link goes with the peer
