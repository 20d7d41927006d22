"""Low-level controllers the world calls once per control tick, under its lock.

Each turns a commanded goal (a joint trajectory, a finger width, a path) into
actuator set-points; physics (contacts, friction, torque limits) decides what
actually happens. ``active`` stays true until the motion has settled, so a
waiter returns only when the device is really still.
"""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING, Optional, Sequence

if TYPE_CHECKING:
    import mujoco
    import numpy as np


class Controller:
    active: bool = False

    def update(self, t: float) -> None:  # pragma: no cover - interface
        raise NotImplementedError


class ArmController(Controller):
    """Follows a time-stamped joint trajectory with the arm's position servos."""

    SETTLE_VEL = 0.02  # rad/s
    SETTLE_MAX = 1.0  # s of sim time allowed to settle after the trajectory ends

    def __init__(self, model: "mujoco.MjModel", data: "mujoco.MjData", joints: Sequence[str]) -> None:
        import numpy as np

        self.m, self.d = model, data
        self.qadr = np.array([model.joint(j).qposadr[0] for j in joints])
        self.dadr = np.array([model.joint(j).dofadr[0] for j in joints])
        self.act = np.array([model.actuator(j).id for j in joints])
        self._times: list[float] = []
        self._knots: Optional["np.ndarray"] = None
        self._settle_until = 0.0
        self.active = False

    @property
    def q(self) -> "np.ndarray":
        return self.d.qpos[self.qadr].copy()

    @property
    def qd(self) -> "np.ndarray":
        return self.d.qvel[self.dadr].copy()

    def hold(self, q: Optional[Sequence[float]] = None) -> None:
        import numpy as np

        self.d.ctrl[self.act] = self.q if q is None else np.asarray(q)

    def follow(self, t0: float, times: Sequence[float], knots: "np.ndarray") -> None:
        """Track ``knots[i]`` at ``t0 + times[i]``; ``times[0]`` is 0."""
        self._times = [t0 + t for t in times]
        self._knots = knots
        self._settle_until = self._times[-1] + self.SETTLE_MAX
        self.active = True

    def stop(self, t: float) -> None:
        """Hold where the arm is now, then settle."""
        import numpy as np

        self._knots = None
        self._times = []
        # Brake toward the current position plus a little of the current motion.
        self.d.ctrl[self.act] = self.q + 0.02 * np.clip(self.qd, -1, 1)
        self._settle_until = t + self.SETTLE_MAX
        self.active = True

    def update(self, t: float) -> None:
        import numpy as np

        if not self.active:
            return
        if self._knots is not None:
            times, knots = self._times, self._knots
            if t >= times[-1]:
                self.d.ctrl[self.act] = knots[-1]
                self._knots = None
            else:
                i = max(0, bisect.bisect_right(times, t) - 1)
                a = (t - times[i]) / max(times[i + 1] - times[i], 1e-9)
                self.d.ctrl[self.act] = knots[i] + a * (knots[i + 1] - knots[i])
            return
        settled = float(np.max(np.abs(self.qd))) < self.SETTLE_VEL and \
            float(np.max(np.abs(self.q - self.d.ctrl[self.act]))) < 0.01
        if settled or t >= self._settle_until:
            self.active = False


def joint_trajectory(q0: "np.ndarray", q1: "np.ndarray", speed: float, dt: float = 0.02) -> tuple[list[float], "np.ndarray"]:
    """Smooth (cubic time-scaled) joint path whose fastest joint peaks at ``speed``."""
    import numpy as np

    dist = float(np.max(np.abs(q1 - q0)))
    # Peak speed of a cubic profile is 1.5 x the mean speed.
    duration = max(1.5 * dist / speed, 0.05)
    n = max(2, int(math.ceil(duration / dt)) + 1)
    s = np.linspace(0.0, 1.0, n)
    s = 3 * s**2 - 2 * s**3
    return list(np.linspace(0.0, duration, n)), q0 + s[:, None] * (q1 - q0)


class GripperController(Controller):
    """Ramps both finger set-points at the gripper's speed with a force limit."""

    SPEED = 0.12  # m/s of the opening width
    SETTLE_VEL = 0.002

    def __init__(self, model: "mujoco.MjModel", data: "mujoco.MjData", stroke: float) -> None:
        self.m, self.d = model, data
        self.stroke = stroke
        self.joints = [model.joint(f"finger_{s}") for s in ("left", "right")]
        self.acts = [model.actuator(f"finger_{s}").id for s in ("left", "right")]
        self.target = 2 * stroke
        self._set = 2 * stroke
        self._t_last: Optional[float] = None
        self._min_until = 0.0
        self.active = False
        # A perturbation (slip) caps the force until the next reset.
        self.force_override: Optional[float] = None
        self.closing = False

    @property
    def width(self) -> float:
        return float(sum(self.d.qpos[j.qposadr[0]] for j in self.joints))

    @property
    def speed(self) -> float:
        return float(max(abs(self.d.qvel[j.dofadr[0]]) for j in self.joints))

    def set_force(self, force: float) -> None:
        if self.force_override is not None:
            force = min(force, self.force_override)
        for a in self.acts:
            self.m.actuator_forcerange[a] = (-force, force)

    def command(self, width: float, force: float, t: float) -> None:
        self.set_force(force)
        self.closing = width < self.width
        self._set = self.width
        # Closing aims past the object so the force limit, not the set-point, grips it.
        self.target = width if width > 0.0 else -0.01
        self._t_last = t
        self._min_until = t + 0.05
        self.active = True

    def stop(self, t: float) -> None:
        self.target = self._set = self.width
        self._t_last = t
        self._min_until = t
        self.active = True

    def update(self, t: float) -> None:
        if not self.active:
            return
        dt = 0.0 if self._t_last is None else t - self._t_last
        self._t_last = t
        step = self.SPEED * dt
        if abs(self.target - self._set) <= step:
            self._set = self.target
        else:
            self._set += step if self.target > self._set else -step
        half = self._set / 2
        for a in self.acts:
            # The servo set-point may go below 0 (past closed): the joint limit stops it.
            self.d.ctrl[a] = half
        if self._set == self.target and t >= self._min_until and self.speed < self.SETTLE_VEL:
            self.active = False
