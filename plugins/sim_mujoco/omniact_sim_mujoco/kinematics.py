"""Forward and inverse kinematics of the simulated arm, on a private MjData so
solving never disturbs the running physics."""

from __future__ import annotations

import math
import threading
from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    import mujoco
    import numpy as np

from omniact_sdk.hal import Pose


class IKError(ValueError):
    """No joint solution reaches the pose (out of reach or at a singularity)."""


def rotvec_to_mat(rx: float, ry: float, rz: float) -> "np.ndarray":
    import numpy as np

    theta = math.sqrt(rx * rx + ry * ry + rz * rz)
    if theta < 1e-12:
        return np.eye(3)
    k = np.array([rx, ry, rz]) / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * kx + (1 - math.cos(theta)) * kx @ kx


def mat_to_rotvec(r: "np.ndarray") -> tuple[float, float, float]:
    import numpy as np

    cos = max(-1.0, min(1.0, (float(np.trace(r)) - 1.0) / 2.0))
    theta = math.acos(cos)
    if theta < 1e-9:
        return (0.0, 0.0, 0.0)
    if math.pi - theta < 1e-6:
        # Near pi the skew part vanishes: take the axis from the diagonal.
        axis = np.sqrt(np.maximum((np.diag(r) + 1.0) / 2.0, 0.0))
        i = int(np.argmax(axis))
        for j in range(3):
            if j != i and r[i, j] < 0:
                axis[j] = -axis[j]
        axis = axis / np.linalg.norm(axis)
        return tuple(float(v) for v in axis * theta)  # type: ignore[return-value]
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2 * math.sin(theta))
    return tuple(float(c) for c in v * theta)  # type: ignore[return-value]


def top_down(yaw: float) -> "np.ndarray":
    """Tool z pointing down, rotated ``yaw`` about the vertical."""
    import numpy as np

    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def rotation_error(target: "np.ndarray", current: "np.ndarray") -> "np.ndarray":
    import numpy as np

    return np.array(mat_to_rotvec(target @ current.T))


class ArmKinematics:
    """FK/IK for the joints ``joint_names`` and the tool site ``site``."""

    def __init__(self, model: "mujoco.MjModel", joint_names: Sequence[str], site: str,
                 limits: Sequence[tuple[float, float]]) -> None:
        import mujoco
        import numpy as np

        self._mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.qadr = np.array([model.joint(n).qposadr[0] for n in joint_names])
        self.dadr = np.array([model.joint(n).dofadr[0] for n in joint_names])
        self.site = model.site(site).id
        self.lo = np.array([lo for lo, _ in limits])
        self.hi = np.array([hi for _, hi in limits])
        self._lock = threading.Lock()  # the private MjData is shared by FK and IK callers

    def fk(self, q: Sequence[float]) -> tuple["np.ndarray", "np.ndarray"]:
        with self._lock:
            d = self.data
            d.qpos[self.qadr] = q
            self._mj.mj_kinematics(self.model, d)
            return d.site_xpos[self.site].copy(), d.site_xmat[self.site].reshape(3, 3).copy()

    def fk_pose(self, q: Sequence[float]) -> Pose:
        p, r = self.fk(q)
        return Pose(x=float(p[0]), y=float(p[1]), z=float(p[2]), **dict(zip(("rx", "ry", "rz"), mat_to_rotvec(r))))

    def ik(self, pos: Sequence[float], rot: "np.ndarray", q0: Sequence[float], *,
           tol: float = 2e-4, max_iter: int = 300) -> "np.ndarray":
        """Damped least squares from ``q0``; raises IKError if it does not converge."""
        with self._lock:
            return self._ik(pos, rot, q0, tol, max_iter)

    def _ik(self, pos: Sequence[float], rot: "np.ndarray", q0: Sequence[float], tol: float,
            max_iter: int) -> "np.ndarray":
        import numpy as np

        mj, m, d = self._mj, self.model, self.data
        q = np.array(q0, dtype=float)
        target = np.asarray(pos, dtype=float)
        jp = np.zeros((3, m.nv))
        jr = np.zeros((3, m.nv))
        lam = 1e-3
        err_norm = math.inf
        for _ in range(max_iter):
            d.qpos[self.qadr] = q
            mj.mj_kinematics(m, d)
            mj.mj_comPos(m, d)
            p = d.site_xpos[self.site]
            r = d.site_xmat[self.site].reshape(3, 3)
            err = np.concatenate([target - p, 0.5 * rotation_error(rot, r)])
            err_norm = float(np.linalg.norm(err))
            if err_norm < tol:
                return q
            mj.mj_jacSite(m, d, jp, jr, self.site)
            j = np.vstack([jp[:, self.dadr], jr[:, self.dadr]])
            dq = j.T @ np.linalg.solve(j @ j.T + lam * np.eye(6), err)
            step = np.linalg.norm(dq)
            if step > 0.3:
                dq *= 0.3 / step
            q = np.clip(q + dq, self.lo, self.hi)
        raise IKError(f"no joint solution for position {np.round(target, 3).tolist()} (residual {err_norm:.4f}); "
                      "the pose is probably out of the arm's reach")
