"""The Robotiq 2F-85 logic over the URCap socket (against the URCap stand-in
with a real gripper's acknowledgement lag): the HAL gripper contract, and one
test per Robotiq defect of issue 15 (each failed on the driver before the
refactor). The register model and calibration are checked here too."""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st

from omniact_sdk.errors import MissingExtraError
from omniact_sdk.hal import DeviceNotConnectedError
from omniact_sdk.testing.hal_contract import GripperContract

from omniact_ur5e.robotiq import (
    ActionRequest, Calibration, GripperFaultError, GripperStatus, ObjectStatus, Robotiq2F85, Robotiq2F85Config,
    Robotiq2F85Rtu, Robotiq2F85RtuConfig, Status,
)


def urcap_gripper(peer, **config) -> Robotiq2F85:
    return Robotiq2F85(Robotiq2F85Config(host="127.0.0.1", port=peer.port, **config), name="gripper")


class TestRobotiqOverURCap(GripperContract):
    @pytest.fixture
    def make_device(self, make_urcap):
        peer = make_urcap()
        return lambda: urcap_gripper(peer)

    @pytest.fixture
    def make_device_with_object(self, make_urcap, make_fingers):
        peer = make_urcap(make_fingers(object_at=150))
        return lambda: urcap_gripper(peer)


# -- issue 15: Robotiq close races -----------------------------------------------


def test_close_waits_for_the_echo_before_trusting_obj(make_urcap, make_fingers):
    # Before: OBJ was read right after SET POS; the previous move's OBJ=3 ended close() at once, holding=False.
    peer = make_urcap(make_fingers(object_at=150, ack_lag=0.02))
    with urcap_gripper(peer) as g:
        g.open()
        g.close(force=100)
        state = g.get_state()
        assert state.holding is True
        assert state.width == pytest.approx(g.calibration.width(150), abs=1e-6)
        assert not state.moving


def test_wait_false_reports_the_new_move_not_the_old_one(make_urcap, make_fingers):
    peer = make_urcap(make_fingers(ack_lag=0.02))
    with urcap_gripper(peer) as g:
        g.open()
        g.close(wait=False)
        assert g.get_state().moving is True


# -- issue 15: Robotiq gaps --------------------------------------------------------


def test_activation_resets_first_so_a_fault_is_cleared(make_urcap, make_fingers):
    # Before: STA=3 skipped the activation, so a fault stayed until a power cycle.
    fingers = make_fingers(ack_lag=0.0, activation_time=0.0)
    peer = make_urcap(fingers)
    fingers.write(ActionRequest(act=True))  # left active by an earlier session, then faulted
    assert fingers.status().sta == GripperStatus.ACTIVE
    fingers.inject_fault(0x0E)
    fingers.ack_lag = 0.02
    with urcap_gripper(peer):
        assert fingers.status().flt == 0
        assert fingers.status().sta == GripperStatus.ACTIVE
    sets = [line for line in peer.lines if line.startswith("SET")]
    reset = next(i for i, line in enumerate(sets) if "ACT 0" in line)
    assert "ATR 0" in sets[reset]
    assert any("ACT 1" in line for line in sets[reset + 1:])


def test_fault_mid_grip_is_a_clear_error_and_reactivation_clears_it(make_urcap, make_fingers):
    # Before: FLT was never read; the stalled fingers gave a timeout that did not say why.
    fingers = make_fingers()
    peer = make_urcap(fingers)
    with urcap_gripper(peer, move_timeout=2.0) as g:
        g.open()
        fingers.fault_at = (120, 0x0E)
        with pytest.raises(GripperFaultError, match="overcurrent") as err:
            g.close()
        assert err.value.code == 0x0E
        assert "activate again" in str(err.value)
        stuck = g.get_state().width
        assert stuck == pytest.approx(g.calibration.width(120), abs=1e-6)
        g.deactivate()
        g.activate()
        g.close()
        assert g.get_state().width < stuck


def test_auto_calibration_measures_the_end_counts(make_urcap, make_fingers):
    # Before: the width assumed 0-255; a 2F-85 closes at about 228, read as 9 mm apart.
    peer = make_urcap(make_fingers(open_end=4, closed_end=228))
    with urcap_gripper(peer, auto_calibrate=True) as g:
        assert (g.calibration.open_count, g.calibration.closed_count) == (4, 228)
        g.close()
        assert g.get_state().width == pytest.approx(0.0, abs=1e-6)
        g.open()
        assert g.get_state().width == pytest.approx(g.config.max_width, abs=1e-6)
        g.move_to(0.040)
        assert g.get_state().width == pytest.approx(0.040, abs=g.config.max_width / 200)


def test_configured_end_counts_are_used(make_urcap, make_fingers):
    peer = make_urcap(make_fingers(open_end=4, closed_end=228))
    with urcap_gripper(peer, open_count=4, closed_count=228) as g:
        g.close()
        assert g.get_state().width == pytest.approx(0.0, abs=1e-6)


def test_calibration_refuses_an_object_between_the_fingers(make_urcap, make_fingers):
    peer = make_urcap(make_fingers(object_at=150))
    g = urcap_gripper(peer, auto_calibrate=True)
    g.configure()
    with pytest.raises(Exception, match="calibration closed on an object"):
        g.activate()
    g.shutdown()


# -- the rest of the driver ----------------------------------------------------------


def test_grasp_returns_the_command_as_quantised(make_urcap, make_fingers):
    peer = make_urcap(make_fingers(object_at=150))
    with urcap_gripper(peer) as g:
        sent = g.close(force=100)
        assert sent.width == 0.0 and sent.force == pytest.approx(100, abs=1.0)


def test_unreachable_urcap_is_a_connection_error():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    g = Robotiq2F85(Robotiq2F85Config(host="127.0.0.1", port=port, timeout=0.5))
    with pytest.raises(DeviceNotConnectedError, match=str(port)):
        g.configure()


def test_missing_pyserial_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "serial", None)
    g = Robotiq2F85Rtu(Robotiq2F85RtuConfig(port="/dev/ttyUSB0"))
    with pytest.raises(MissingExtraError, match=r"omniact-ur5e\[rtu\]"):
        g.configure()


def test_plugin_registers_both_transports_without_importing_pyserial(make_plugin_host):
    assert {"ur5e.robotiq_2f85", "ur5e.robotiq_2f85_rtu"} <= set(make_plugin_host("ur5e").drivers())
    code = ("import sys, omniact_ur5e.plugin, omniact_ur5e.robotiq; "
            "assert 'serial' not in sys.modules and 'rtde_control' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_old_urcap_config_keys_still_validate():
    cfg = Robotiq2F85Config.model_validate({"host": "192.168.1.10", "port": 63352, "timeout": 2.0,
                                            "move_timeout": 5.0, "speed": 200})
    assert cfg.speed == 200 and cfg.auto_calibrate is False


# -- register model and calibration ---------------------------------------------------


def test_action_request_layout_is_the_manuals():
    req = ActionRequest(act=True, gto=True, position=255, speed=255, force=255)
    assert req.to_bytes() == bytes.fromhex("09 00 00 ff ff ff")
    assert ActionRequest.from_bytes(req.to_bytes()) == req
    assert ActionRequest(act=True, atr=True).to_bytes()[0] == 0x11


def test_status_layout_round_trips():
    st = Status(act=True, gto=True, sta=GripperStatus.ACTIVE, obj=ObjectStatus.CONTACT_CLOSING, flt=0x0E, kflt=2,
                echo=200, position=150, current=30)
    data = st.to_bytes()
    assert data[0] == 0b1011_1001  # gOBJ 2, gSTA 3, gGTO 1, gACT 1
    assert data[2] == 0x2E
    assert Status.from_bytes(data) == st
    assert st.holding


def test_calibration_maps_the_measured_span():
    cal = Calibration(open_count=4, closed_count=228, max_width=0.085)
    assert cal.width(228) == 0.0 and cal.width(4) == pytest.approx(0.085)
    assert cal.width(255) == 0.0 and cal.width(0) == pytest.approx(0.085)  # clamped beyond the ends
    assert cal.count(0.0) == 228 and cal.count(0.085) == 4
    with pytest.raises(ValueError):
        Calibration(open_count=200, closed_count=100)


@given(st.booleans(), st.booleans(), st.booleans(), st.booleans(), st.integers(0, 255), st.integers(0, 255),
       st.integers(0, 255))
def test_every_action_request_round_trips(act, gto, atr, ard, position, speed, force):
    req = ActionRequest(act=act, gto=gto, atr=atr, ard=ard, position=position, speed=speed, force=force)
    assert ActionRequest.from_bytes(req.to_bytes()) == req


@given(st.binary(min_size=2, max_size=32), st.data())  # a Modbus frame is at least 4 bytes
def test_crc_catches_every_single_bit_error(frame, data):
    from omniact_ur5e.robotiq import modbus

    sent = modbus.with_crc(frame)
    assert modbus.crc_ok(sent)
    bit = data.draw(st.integers(0, 8 * len(sent) - 1))
    hit = bytearray(sent)
    hit[bit // 8] ^= 1 << (bit % 8)
    assert not modbus.crc_ok(bytes(hit))
