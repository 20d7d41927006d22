"""The tabletop scene's world (:class:`TabletopWorld`): its rig (arm and
gripper controllers), its truth (which container an object is in, what the
fingers hold) and its perturbations (a slip after the lift, a push that keeps
the object in its container)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Optional, Sequence

from .controllers import ArmController, GripperController, joint_trajectory
from .kinematics import ArmKinematics, IKError, rotation_error
from .mjcf_tabletop import PARKING as PARKING_XY
from .mjcf_ur5e import FINGER_STROKE, HOME_JOINTS, JOINT_LIMITS, JOINTS
from .world import SimWorld

if TYPE_CHECKING:
    import numpy as np

    from .oracle import GripperTruth
    from .scene import ContainerSpec, TabletopScene


class ArmRig:
    """Commands for the simulated arm (called by the HAL driver under the world lock)."""

    def __init__(self, world: "SimWorld") -> None:
        self.world = world
        self.ctl = ArmController(world.model, world.data, JOINTS)
        self.kin = ArmKinematics(world.model, JOINTS, "tcp", JOINT_LIMITS)

    def reset(self, q: Sequence[float] = HOME_JOINTS) -> None:
        d = self.world.data
        d.qpos[self.ctl.qadr] = q
        d.qvel[self.ctl.dadr] = 0.0
        self.ctl.hold(q)

    def move_joints(self, q: Sequence[float], speed: float) -> None:
        import numpy as np

        with self.world.lock:
            q0 = self.ctl.q
            times, knots = joint_trajectory(q0, np.asarray(q, dtype=float), speed)
            self.ctl.follow(self.world.time, times, knots)

    def move_linear(self, pos: Sequence[float], rot: "np.ndarray", speed: float, max_joint_speed: float) -> None:
        """Straight-line TCP path (slerped orientation), IK at 5 mm steps; raises IKError."""
        import numpy as np

        from .kinematics import mat_to_rotvec, rotvec_to_mat

        with self.world.lock:
            q = self.ctl.q
            p0, r0 = self.kin.fk(q)
        p1 = np.asarray(pos, dtype=float)
        dist = float(np.linalg.norm(p1 - p0))
        ang = float(np.linalg.norm(rotation_error(rot, r0)))
        n = max(2, int(math.ceil(max(dist / 0.005, ang / 0.03))) + 1)
        rv = np.array(mat_to_rotvec(rot @ r0.T))
        knots = [q]
        for i in range(1, n):
            s = i / (n - 1)
            s = 3 * s**2 - 2 * s**3
            q = self.kin.ik(p0 + s * (p1 - p0), rotvec_to_mat(*(s * rv)) @ r0, q)
            knots.append(q)
        arr = np.array(knots)
        # Time so the TCP peaks at `speed` and no joint exceeds its limit.
        duration = max(1.5 * dist / speed, 1.5 * ang / 0.5, 0.05)
        dq = float(np.max(np.abs(np.diff(arr, axis=0)).sum(axis=0)))
        duration = max(duration, 1.5 * dq / max_joint_speed)
        times = list(np.linspace(0.0, duration, n))
        # The smoothstep is in the knot spacing, so time them uniformly.
        with self.world.lock:
            self.ctl.follow(self.world.time, times, arr)

    def stop(self) -> None:
        with self.world.lock:
            self.ctl.stop(self.world.time)


class GripperRig:
    def __init__(self, world: "SimWorld") -> None:
        self.world = world
        self.ctl = GripperController(world.model, world.data, FINGER_STROKE)
        m = world.model
        self.pads = {m.geom(f"finger_{s}/pad").id for s in ("left", "right")}
        self.pad_left = m.geom("finger_left/pad").id
        self.pad_right = m.geom("finger_right/pad").id

    def reset(self) -> None:
        d = self.world.data
        for j in self.ctl.joints:
            d.qpos[j.qposadr[0]] = FINGER_STROKE
        for a in self.ctl.acts:
            d.ctrl[a] = FINGER_STROKE

    def command(self, width: float, force: float) -> None:
        with self.world.lock:
            self.ctl.command(width, force, self.world.time)

    def stop(self) -> None:
        with self.world.lock:
            self.ctl.stop(self.world.time)

    def held_object(self) -> Optional[str]:
        """The object touched by both finger pads, if any (true state)."""
        w, m, d = self.world, self.world.model, self.world.data
        left: set[str] = set()
        right: set[str] = set()
        for i in range(d.ncon):
            c = d.contact[i]
            for pad, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if pad in (self.pad_left, self.pad_right):
                    name = w.object_of_body(int(m.geom_bodyid[other]))
                    if name:
                        (left if pad == self.pad_left else right).add(name)
        both = sorted(left & right)
        return both[0] if both else None

    def lifted(self, name: str) -> bool:
        """True when ``name`` touches nothing but the gripper's fingers."""
        w, m, d = self.world, self.world.model, self.world.data
        robot = set(self.pads) | {m.geom(f"finger_{s}/link").id for s in ("left", "right")}
        for i in range(d.ncon):
            c = d.contact[i]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if w.object_of_body(int(m.geom_bodyid[a])) == name and b not in robot:
                    return False
        return True


def attach_tabletop(world: "SimWorld") -> None:
    world.arm = ArmRig(world)
    world.gripper = GripperRig(world)
    world.arm.reset()
    world.gripper.reset()
    world.controllers.extend([world.arm.ctl, world.gripper.ctl])


def container_of(world: "SimWorld", name: str) -> str:
    """Where object ``name`` is: a container name, ``table``, ``held``, ``floor`` or ``removed``."""
    scene: "TabletopScene" = world.scene  # type: ignore[assignment]
    pos, _ = world.object_pose(name)
    x, y, z = (float(v) for v in pos)
    if math.hypot(x - PARKING_XY[0], y - PARKING_XY[1]) < 1.0:
        return "removed"
    if z < -0.3:
        return "floor"
    for c in scene.containers:
        if c.kind == "area":
            continue
        if c.contains_xy(x, y, margin=0.005) and z < c.floor + c.wall + 0.12:
            return c.name
    if abs(x - scene.table_center[0]) <= scene.table_half[0] and abs(y - scene.table_center[1]) <= scene.table_half[1] \
            and z > -0.05:
        area = next((c for c in scene.containers if c.kind == "area" and c.contains_xy(x, y, 0.02)), None)
        return area.name if area is not None else "table"
    return "floor"


def rest_height(world: "SimWorld", container: "ContainerSpec") -> float:
    return container.floor if container.kind != "area" else 0.0


class TabletopWorld(SimWorld):
    """The UR5e desk: arm, gripper, tray, basket and the objects on the table."""

    kind: ClassVar[str] = "tabletop"
    scene: "TabletopScene"

    def _model_xml(self) -> str:
        from .mjcf_tabletop import tabletop_xml

        return tabletop_xml(self.scene)

    def _attach_rig(self) -> None:
        attach_tabletop(self)

    def where(self, name: str) -> str:
        return container_of(self, name)

    def gripper_truth(self) -> "GripperTruth":
        from .oracle import GripperTruth

        return GripperTruth(width=round(self.gripper.ctl.width, 5), holding=self.gripper.held_object())

    def parking_spot(self, index: int) -> tuple[float, float, float]:
        return (PARKING_XY[0] + 0.4 * index, PARKING_XY[1], -self.scene.table_height + 0.5)

    def displace_region(self, name: str, pos: Any) -> Optional[Callable[[float, float], bool]]:
        """Inside the object's container, or on the table and out of every container."""
        where = container_of(self, name)
        geom = next(o for o in self.scene.objects if o.name == name).geometry
        r = max(geom.size[0], geom.size[1] if geom.shape == "box" else geom.size[0]) + 0.01
        for c in self.scene.containers:
            if c.name == where and c.kind != "area":
                return lambda x, y, c=c: abs(x - c.x) <= c.half_x - r and abs(y - c.y) <= c.half_y - r
        others = [c for c in self.scene.containers if c.kind != "area"]
        return lambda x, y: (0.2 < x < 0.75 and abs(y) < 0.6 and
                             not any(c.contains_xy(x, y, margin=r + 0.01) for c in others))

    def perturb_slip_after_lift(self, target: str, magnitude: Optional[float]) -> tuple[str, str]:
        """The grasp loosens: grip force and pad friction drop, physics lets the object slide out."""
        m, g = self.model, self.gripper
        force = 0.8 if magnitude is None else float(magnitude)
        g.ctl.set_force(force)
        g.ctl.force_override = force
        for pad in g.pads:
            m.geom_friction[pad, 0] = 0.1
        held = g.held_object() or target
        if held:
            for gid in range(m.ngeom):
                if self.object_of_body(int(m.geom_bodyid[gid])) == held:
                    m.geom_friction[gid, 0] = 0.1
        return held or "gripper", f"grip force dropped to {force} N and pad friction to 0.1"


__all__ = ["ArmRig", "GripperRig", "IKError", "TabletopWorld", "attach_tabletop", "container_of", "rest_height"]
