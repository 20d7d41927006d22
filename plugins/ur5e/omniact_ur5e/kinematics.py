"""UR5e forward kinematics from Universal Robots' published DH parameters.

Used by the driver so that joint moves are checked against the workspace box
before they are sent (the HAL checks Cartesian targets directly)."""

from __future__ import annotations

import math
from typing import Sequence

from omniact_sdk.hal import Pose

# Universal Robots, "DH parameters for calculations of kinematics and dynamics" (UR5e).
D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)
A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)
ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

Matrix = list[list[float]]


def _dh(theta: float, d: float, a: float, alpha: float) -> Matrix:
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ]


def _mul(x: Matrix, y: Matrix) -> Matrix:
    return [[sum(x[i][k] * y[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def _rotvec(r: Matrix) -> tuple[float, float, float]:
    """Rotation matrix -> axis-angle vector (the UR pose convention)."""
    cos = max(-1.0, min(1.0, (r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0))
    angle = math.acos(cos)
    if angle < 1e-9:
        return (0.0, 0.0, 0.0)
    if math.pi - angle < 1e-3:
        # Near 180 degrees sin(angle) -> 0: take the axis from the symmetric part,
        # (R + R^T)/2 = cos I + (1 - cos) k k^T. The largest-diagonal column of k k^T
        # is k times |k_i|, so the other components' signs are right relative to it.
        b = [[((r[i][j] + r[j][i]) / 2.0 - (cos if i == j else 0.0)) / (1.0 - cos) for j in range(3)]
             for i in range(3)]
        i = max(range(3), key=lambda n: b[n][n])
        norm = math.sqrt(max(b[i][i], 1e-18))
        axis = [b[j][i] / norm for j in range(3)]
        # Short of exactly 180 degrees, the antisymmetric part (2 sin(angle) k) still tells k from -k.
        w = (r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1])
        if sum(a * c for a, c in zip(axis, w)) < 0:
            axis = [-v for v in axis]
        scale = math.sqrt(sum(v * v for v in axis))
        return tuple(v / scale * angle for v in axis)  # type: ignore[return-value]
    k = angle / (2 * math.sin(angle))
    return (k * (r[2][1] - r[1][2]), k * (r[0][2] - r[2][0]), k * (r[1][0] - r[0][1]))


def _pose_matrix(pose: Sequence[float]) -> Matrix:
    x, y, z, rx, ry, rz = pose
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    t: Matrix = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    if angle > 1e-12:
        kx, ky, kz = rx / angle, ry / angle, rz / angle
        c, s, v = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
        t[0][:3] = [c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s]
        t[1][:3] = [ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s]
        t[2][:3] = [kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v]
    t[0][3], t[1][3], t[2][3] = x, y, z
    return t


def forward_kinematics(joints: Sequence[float], tcp: Sequence[float] = (0.0,) * 6) -> Pose:
    """Pose of the TCP (``tcp``: its offset from the flange, as given to ``setTcp``;
    zero: the flange) in the controller's base frame for six joint angles (rad)."""
    if len(joints) != 6:
        raise ValueError(f"UR5e has 6 joints, got {len(joints)}")
    t: Matrix = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    for q, d, a, alpha in zip(joints, D, A, ALPHA):
        t = _mul(t, _dh(q, d, a, alpha))
    if any(tcp):
        t = _mul(t, _pose_matrix(tcp))
    rx, ry, rz = _rotvec(t)
    return Pose(x=t[0][3], y=t[1][3], z=t[2][3], rx=rx, ry=ry, rz=rz)
