"""UR5e driver: kinematics, connection guards against real sockets and
missing-extra errors. The Robotiq gripper's tests are in test_robotiq*.py."""

from __future__ import annotations

import math
import random
import socket
import sys
import time

import pytest

from omniact_sdk.errors import MissingExtraError
from omniact_sdk.hal import DeviceNotConnectedError, SafetyLimitError

from omniact_ur5e.arm import RTDE_PORT, UR5eArm, UR5eConfig
from omniact_ur5e.kinematics import forward_kinematics


def _loopback_host() -> str:
    # A random 127.x.y.z keeps port 30004 free of anything else on this machine.
    return f"127.{random.randint(1, 254)}.{random.randint(1, 254)}.{random.randint(2, 254)}"


def test_forward_kinematics_matches_published_zero_pose():
    pose = forward_kinematics([0.0] * 6)
    assert (pose.x, pose.y, pose.z) == pytest.approx((-0.8172, -0.2329, 0.0628), abs=1e-4)


def test_forward_kinematics_base_rotation_is_a_yaw():
    a, b = forward_kinematics([0.0] * 6), forward_kinematics([math.pi / 2] + [0.0] * 5)
    assert math.hypot(a.x, a.y) == pytest.approx(math.hypot(b.x, b.y), abs=1e-9)
    assert b.z == pytest.approx(a.z, abs=1e-9)


def _rotation(pose):
    rx, ry, rz = pose.rx, pose.ry, pose.rz
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    k = [v / angle for v in (rx, ry, rz)]
    c, s, v = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return [[c + k[0] * k[0] * v, k[0] * k[1] * v - k[2] * s, k[0] * k[2] * v + k[1] * s],
            [k[1] * k[0] * v + k[2] * s, c + k[1] * k[1] * v, k[1] * k[2] * v - k[0] * s],
            [k[2] * k[0] * v - k[1] * s, k[2] * k[1] * v + k[0] * s, c + k[2] * k[2] * v]]


@pytest.mark.parametrize("q", [(0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0),
                               (0.3, -1.2, 1.0, -1.4, -1.57, 0.2), (0.0, -1.9, 1.9, -1.571, -1.571, 0.0)])
def test_rotation_vector_reproduces_the_rotation(q):
    """Near 180 degrees the old axis formula got the sign of a component wrong:
    at q=(0,-pi/2,0,-pi/2,0,0) it said axis (0,1,1); the rotation is about (0,1,-1)."""
    import omniact_ur5e.kinematics as kin

    t = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    for qi, d, a, alpha in zip(q, kin.D, kin.A, kin.ALPHA):
        t = kin._mul(t, kin._dh(qi, d, a, alpha))
    got = _rotation(forward_kinematics(q))
    for i in range(3):
        assert got[i] == pytest.approx(t[i][:3], abs=1e-6)


def test_workspace_limits_the_tcp_not_the_flange():
    """With a 2F-85 the fingertips are 15 cm below the flange: a joint target whose
    flange stays above the table but whose TCP goes through it is refused."""
    box = {"workspace": {"min": (-0.9, -0.9, 0.0), "max": (0.9, 0.9, 1.0)}}
    q = [0.0, -1.9, 1.9, -1.571, -1.571, 0.0]
    flange_z = forward_kinematics(q).z
    lift = [0.0, -1.9, 1.9 - 0.0, -1.571, -1.571, 0.0]
    bare = UR5eArm(UR5eConfig(host="127.0.0.1", limits=box))
    tool = UR5eArm(UR5eConfig(host="127.0.0.1", limits=box, tcp=(0, 0, flange_z + 0.05, 0, 0, 0)))
    bare.check_joints(lift)  # flange above the table
    with pytest.raises(SafetyLimitError, match="workspace"):
        tool.check_joints(lift)


def test_joint_targets_checked_against_workspace_before_connecting():
    arm = UR5eArm(UR5eConfig(host="127.0.0.1", limits={"workspace": {"min": (-0.9, -0.9, 0.0), "max": (0.9, 0.9, 1.0)}}))
    with pytest.raises(SafetyLimitError, match="workspace"):
        arm.check_joints([0.0, math.pi / 4, 0.0, 0.0, 0.0, 0.0])  # upper arm pointing down through the table (z=-0.49)
    arm.check_joints([0.0, -math.pi / 4, 0.0, 0.0, 0.0, 0.0])  # up and forward: allowed
    with pytest.raises(SafetyLimitError, match="outside"):
        arm.check_joints([7.0, 0, 0, 0, 0, 0])


def test_nothing_listening_is_a_clear_connection_error():
    arm = UR5eArm(UR5eConfig(host=_loopback_host(), connect_timeout=1.0), name="ur5e")
    t0 = time.monotonic()
    with pytest.raises(DeviceNotConnectedError, match=f"{RTDE_PORT}"):
        arm.configure()
    assert time.monotonic() - t0 < 5


def test_silent_peer_does_not_hang_configure():
    host = _loopback_host()
    server = socket.socket()
    server.bind((host, RTDE_PORT))
    server.listen(4)  # accepts, never answers
    try:
        arm = UR5eArm(UR5eConfig(host=host, connect_timeout=1.0), name="ur5e")
        t0 = time.monotonic()
        with pytest.raises(DeviceNotConnectedError, match="no RTDE answer"):
            arm.configure()
        assert time.monotonic() - t0 < 10
    finally:
        server.close()


def test_missing_ur_rtde_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "rtde_receive", None)
    arm = UR5eArm(UR5eConfig(host="127.0.0.1"))
    with pytest.raises(MissingExtraError, match=r"omniact-ur5e\[rtde\]"):
        arm.configure()


def test_plugin_registers_drivers_without_heavy_imports(make_plugin_host):
    host = make_plugin_host("ur5e")
    assert set(host.drivers()) >= {"ur5e.arm", "ur5e.robotiq_2f85"}


@pytest.mark.parametrize("accepted, ok", [(1, True), (0, False)])
def test_rtde_version_handshake(accepted, ok):
    import struct
    import threading

    from omniact_ur5e.net import rtde_handshake

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)

    def answer():
        conn, _ = server.accept()
        with conn:
            size, kind, version = struct.unpack(">HBH", conn.recv(5))
            assert (size, kind, version) == (5, ord("V"), 2)
            conn.sendall(struct.pack(">HBB", 4, ord("V"), accepted))

    t = threading.Thread(target=answer, daemon=True)
    t.start()
    try:
        if ok:
            rtde_handshake("127.0.0.1", server.getsockname()[1], 2.0, "ur5e")
        else:
            with pytest.raises(DeviceNotConnectedError, match="refused RTDE protocol"):
                rtde_handshake("127.0.0.1", server.getsockname()[1], 2.0, "ur5e")
    finally:
        t.join(2)
        server.close()
