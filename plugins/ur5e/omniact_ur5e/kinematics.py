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
    if math.pi - angle < 1e-6:
        # Near 180 degrees the off-diagonal formula is unstable: use the diagonal.
        x = math.sqrt(max(0.0, (r[0][0] + 1) / 2))
        y = math.copysign(math.sqrt(max(0.0, (r[1][1] + 1) / 2)), r[0][1] or 1.0)
        z = math.copysign(math.sqrt(max(0.0, (r[2][2] + 1) / 2)), r[0][2] or 1.0)
        return (x * angle, y * angle, z * angle)
    k = angle / (2 * math.sin(angle))
    return (k * (r[2][1] - r[1][2]), k * (r[0][2] - r[2][0]), k * (r[1][0] - r[0][1]))


def forward_kinematics(joints: Sequence[float]) -> Pose:
    """Tool-flange pose in the base frame for six joint angles (rad)."""
    if len(joints) != 6:
        raise ValueError(f"UR5e has 6 joints, got {len(joints)}")
    t: Matrix = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    for q, d, a, alpha in zip(joints, D, A, ALPHA):
        t = _mul(t, _dh(q, d, a, alpha))
    rx, ry, rz = _rotvec(t)
    return Pose(x=t[0][3], y=t[1][3], z=t[2][3], rx=rx, ry=ry, rz=rz)
