"""Kinematics and motion profiles of the emulated arm (numpy).

Poses are in the UR controller's base frame (DH, Universal Robots' published
UR5e parameters), as the real controller reports them over RTDE."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..kinematics import A, ALPHA, D

SPEED_LIMIT = math.pi  # rad/s, every UR5e joint
JOINT_LIMITS = np.array([[-2 * math.pi, 2 * math.pi]] * 6)


def rotvec_to_matrix(r: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        return np.eye(3)
    k = r / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def matrix_to_rotvec(m: np.ndarray) -> np.ndarray:
    cos = max(-1.0, min(1.0, (np.trace(m) - 1.0) / 2.0))
    angle = math.acos(cos)
    if angle < 1e-9:
        return np.zeros(3)
    if angle > math.pi - 1e-3:
        # Near 180 degrees: the axis is the column of (R + I)/2 with the largest norm (sign-consistent).
        b = ((m + m.T) / 2.0 - cos * np.eye(3)) / (1.0 - cos)  # = k k^T
        i = int(np.argmax(np.diag(b)))
        axis = b[:, i] / math.sqrt(max(b[i, i], 1e-12))
        axis /= np.linalg.norm(axis)
        w = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
        if float(axis @ w) < 0:  # short of exactly 180 degrees the antisymmetric part tells k from -k
            axis = -axis
        return axis * angle
    w = np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    return w * (angle / (2 * math.sin(angle)))


def pose_to_matrix(p: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = rotvec_to_matrix(np.asarray(p[3:6], dtype=float))
    t[:3, 3] = p[:3]
    return t


def matrix_to_pose(t: np.ndarray) -> np.ndarray:
    return np.concatenate([t[:3, 3], matrix_to_rotvec(t[:3, :3])])


def frames(q: np.ndarray) -> list[np.ndarray]:
    """Base-frame transforms of the joint frames 0..6 (6 is the flange)."""
    t = np.eye(4)
    out = [t]
    for qi, d, a, alpha in zip(q, D, A, ALPHA):
        ct, st, ca, sa = math.cos(qi), math.sin(qi), math.cos(alpha), math.sin(alpha)
        t = t @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                          [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])
        out.append(t)
    return out


def tcp_matrix(q: np.ndarray, tcp: np.ndarray) -> np.ndarray:
    return frames(q)[-1] @ tcp


def jacobian(q: np.ndarray, tcp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    fs = frames(q)
    end = fs[-1] @ tcp
    p = end[:3, 3]
    j = np.zeros((6, 6))
    for i in range(6):
        z, o = fs[i][:3, 2], fs[i][:3, 3]
        j[:3, i] = np.cross(z, p - o)
        j[3:, i] = z
    return j, end


def ik_step(q: np.ndarray, target: np.ndarray, tcp: np.ndarray, iterations: int = 4) -> tuple[np.ndarray, float]:
    """Damped least squares from ``q`` towards the TCP ``target`` (4x4); returns (q, residual)."""
    err = 0.0
    for _ in range(iterations):
        j, cur = jacobian(q, tcp)
        e = np.concatenate([target[:3, 3] - cur[:3, 3], matrix_to_rotvec(target[:3, :3] @ cur[:3, :3].T)])
        err = float(np.linalg.norm(e))
        if err < 1e-7:
            break
        lam = 1e-4
        q = q + j.T @ np.linalg.solve(j @ j.T + lam * np.eye(6), e)
    return q, err


def trapezoid(distance: float, v: float, a: float) -> tuple[float, float, float]:
    """(accel time, cruise time, peak speed) of a rest-to-rest move."""
    if distance <= 0:
        return 0.0, 0.0, 0.0
    ta = v / a
    if a * ta * ta >= distance:  # never reaches v: triangle
        ta = math.sqrt(distance / a)
        return ta, 0.0, a * ta
    return ta, (distance - a * ta * ta) / v, v


def progress(t: float, distance: float, v: float, a: float) -> tuple[float, bool]:
    """Distance covered after ``t`` along a trapezoid; and whether it is done."""
    ta, tc, vp = trapezoid(distance, v, a)
    if t <= 0 or distance <= 0:
        return (distance if distance <= 0 else 0.0), distance <= 0
    if t < ta:
        return 0.5 * a * t * t, False
    s1 = 0.5 * a * ta * ta
    if t < ta + tc:
        return s1 + vp * (t - ta), False
    td = t - ta - tc
    if td < ta:
        return s1 + vp * tc + vp * td - 0.5 * a * td * td, False
    return distance, True


@dataclass
class Motion:
    """One motion being executed: a move, a speed command, a servo target or a stop."""

    kind: str  # movej | movel | speedj | speedl | servoj | stop
    start_q: np.ndarray
    t: float = 0.0
    target_q: Optional[np.ndarray] = None
    start_pose: Optional[np.ndarray] = None  # 4x4
    target_pose: Optional[np.ndarray] = None
    v: float = 1.0
    a: float = 1.0
    distance: float = 0.0
    velocity: Optional[np.ndarray] = None  # speedj/speedl target, stop start velocity
    duration: float = 0.0  # speed commands: 0 = until stopped
    stop_time: float = 0.0
    linear_stop: bool = False
    done: bool = False
    extra: dict = field(default_factory=dict)


def plan_movej(q: np.ndarray, target: np.ndarray, v: float, a: float) -> Motion:
    # UR movej: the joint with the longest way runs at v and a; the others are scaled to finish together.
    return Motion("movej", q.copy(), target_q=target.copy(), v=v, a=a, distance=float(np.max(np.abs(target - q))))


def plan_movel(q: np.ndarray, tcp: np.ndarray, target_pose: np.ndarray, v: float, a: float) -> Motion:
    start = tcp_matrix(q, tcp)
    goal = pose_to_matrix(target_pose)
    dist = float(np.linalg.norm(goal[:3, 3] - start[:3, 3]))
    turn = float(np.linalg.norm(matrix_to_rotvec(goal[:3, :3] @ start[:3, :3].T)))
    # A pure rotation still takes time: UR runs it at v rad/s; we blend both into one path parameter.
    return Motion("movel", q.copy(), start_pose=start, target_pose=goal, v=v, a=a,
                  distance=max(dist, turn * 0.1), extra={"dist": dist, "turn": turn})


def interpolate_pose(start: np.ndarray, goal: np.ndarray, f: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = start[:3, 3] + f * (goal[:3, 3] - start[:3, 3])
    rel = matrix_to_rotvec(goal[:3, :3] @ start[:3, :3].T)
    out[:3, :3] = rotvec_to_matrix(rel * f) @ start[:3, :3]
    return out
