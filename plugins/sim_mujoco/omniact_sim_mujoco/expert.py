"""The scripted pick-and-place expert: locate, approach, descend, grasp, lift,
carry, place, release, retreat. It drives the HAL devices (so safety limits
apply), checks the cancel token every control tick, and trusts only what a
real robot could sense: the object pose it saw at the start (the stand-in for
the paper's VLA perception) and the gripper's width. Whether a grasp holds is
up to contacts and friction."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional

from omniact_sdk.actions import ResultCode, SkillResult
from omniact_sdk.errors import SkillFailure
from omniact_sdk.hal import Gripper, Pose, SafetyLimitError

from .kinematics import IKError, mat_to_rotvec, top_down
from .scene import KIND_ALIASES, ContainerSpec

if TYPE_CHECKING:
    import numpy as np

    from omniact_sdk.skills import CancelToken

    from .drivers import SimArm
    from .world import SimWorld

APPROACH_HEIGHT = 0.12  # above the grasp point
CARRY_CLEARANCE = 0.10  # object bottom above the highest wall on the way
PAD_HALF = 0.02  # finger pad half length
JOINT_SPEED = 1.6  # rad/s for free-space moves
TCP_SPEED = 0.25  # m/s for the straight approach and retreat
GRIP_FORCE = 40.0  # N


class _Cancelled(Exception):
    pass


@dataclass
class Grasp:
    pos: "np.ndarray"  # TCP position at the grasp
    yaw: float
    open_width: float
    bottom_offset: float  # TCP height above the object's bottom


def resolve_item(world: "SimWorld", item: str, source: Optional[str] = None) -> Optional[str]:
    """An object instance for a name a planner used: exact name, or class name
    (the instance in ``source`` first), aliases like "water" for the bottle."""
    from .tabletop import container_of

    key = item.strip().lower().replace(" ", "_")
    names = world.object_names()
    if key in names:
        return key
    kinds = {o.kind for o in world.scene.objects}
    kind = KIND_ALIASES.get(key, key)
    if kind not in kinds and kind.endswith("s") and kind[:-1] in kinds:  # "bowls"
        kind = kind[:-1]
    candidates = [o.name for o in world.scene.objects if o.kind == kind]
    if source is not None:
        here = [n for n in candidates if container_of(world, n) == source]
        if here:
            return here[0]
    return candidates[0] if candidates else None


def resolve_container(world: "SimWorld", name: str) -> Optional[ContainerSpec]:
    key = name.strip().lower().replace(" ", "_")
    for c in world.scene.containers:  # type: ignore[union-attr]
        if c.name == key:
            return c
    return None


def plan_grasp(world: "SimWorld", name: str) -> Grasp:
    import numpy as np

    spec = next(o for o in world.scene.objects if o.name == name)
    g = spec.geometry
    pos, rot = world.object_pose(name)
    h = g.half_height
    bottom = float(pos[2]) - h
    if g.shape == "bottle":
        z = float(pos[2])
    else:
        # Pads reach down to just above what the object stands on.
        z = max(float(pos[2]), bottom + PAD_HALF + 0.006)
    natural = math.atan2(float(pos[1]), float(pos[0])) - math.pi / 2
    if g.shape == "box":
        obj_yaw = math.atan2(rot[1, 0], rot[0, 0])
        # Close across the short side (object y): tool y must lie along it.
        if g.size[0] < g.size[1]:
            obj_yaw += math.pi / 2
        options = [obj_yaw + k * math.pi for k in range(-2, 3)]
        yaw = min(options, key=lambda a: abs(_wrap(a - natural)))
        yaw = natural + _wrap(yaw - natural)
    else:
        yaw = natural
    width = min(0.085, g.grip_width + 0.03)
    return Grasp(pos=np.array([pos[0], pos[1], z]), yaw=yaw, open_width=width, bottom_offset=z - bottom)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def place_spot(world: "SimWorld", container: ContainerSpec, name: str) -> tuple[float, float]:
    """The free point of ``container`` farthest from the objects already in it."""
    from .tabletop import container_of

    spec = next(o for o in world.scene.objects if o.name == name)
    g = spec.geometry
    r = (math.hypot(g.size[0], g.size[1]) if g.shape == "box" else g.size[0]) + 0.01
    others = []
    for o in world.object_names():
        if o != name and container_of(world, o) == container.name:
            p, _ = world.object_pose(o)
            others.append((float(p[0]), float(p[1])))
    best, best_d = (container.x, container.y), -1.0
    nx, ny = 7, 5
    for i in range(nx):
        for j in range(ny):
            x = container.x + (i / (nx - 1) - 0.5) * 2 * max(container.half_x - r, 0.0)
            y = container.y + (j / (ny - 1) - 0.5) * 2 * max(container.half_y - r, 0.0)
            d = min((math.hypot(x - ox, y - oy) for ox, oy in others), default=10.0)
            d -= 0.001 * math.hypot(x - container.x, y - container.y)  # prefer the middle on ties
            if d > best_d:
                best, best_d = (x, y), d
    return best


class PickAndPlaceRun:
    """One execution; ``run()`` returns the SkillResult."""

    def __init__(self, world: "SimWorld", arm: "SimArm", gripper: "Gripper", item: str, source: str, target: str,
                 cancel: Optional["CancelToken"] = None, progress: Optional[Callable[[float, str], None]] = None,
                 skill: str = "pick_and_place") -> None:
        self.world, self.arm, self.gripper = world, arm, gripper
        self.item, self.source, self.target = item, source, target
        self.cancel = cancel
        self.progress = progress or (lambda f, n: None)
        self.skill = skill
        self.phases: list[tuple[str, float]] = []
        self.obj = ""

    # -- helpers -----------------------------------------------------------------
    def _phase(self, name: str, fraction: float) -> None:
        self.phases.append((name, self.world.time))
        self.world.phase(name, skill=self.skill, item=self.obj)
        self.progress(fraction, name)

    def _wait(self, done: Callable[[], bool], timeout: float = 15.0, lost: Optional[Callable[[], bool]] = None) -> None:
        flag = {"lost": False}

        def check() -> bool:
            if lost is not None and lost():
                flag["lost"] = True
                return True
            return done()

        out = self.world.run_until(check, cancel=self.cancel, timeout=timeout)
        if out == "cancelled":
            raise _Cancelled()
        if flag["lost"]:
            raise SkillFailure(ResultCode.FAILED, "lost")
        if out == "timeout":
            raise SkillFailure(ResultCode.TIMEOUT, "the motion did not finish in time")

    def _arm_idle(self) -> bool:
        return not self.world.arm.ctl.active

    def _gripper_idle(self) -> bool:
        return not self.world.gripper.ctl.active

    def _pose(self, pos: "np.ndarray", yaw: float) -> Pose:
        rv = mat_to_rotvec(top_down(yaw))
        return Pose(x=float(pos[0]), y=float(pos[1]), z=float(pos[2]), rx=rv[0], ry=rv[1], rz=rv[2])

    def _move_joints_to(self, pos: "np.ndarray", yaw: float, lost: Optional[Callable[[], bool]] = None) -> None:
        import numpy as np

        q0 = np.array(self.arm.get_state().joints)
        q = self.world.arm.kin.ik(pos, top_down(yaw), q0)
        self.arm.move_joints(tuple(float(v) for v in q), speed=JOINT_SPEED, wait=False)
        self._wait(self._arm_idle, lost=lost)

    def _move_linear_to(self, pos: "np.ndarray", yaw: float, speed: float = TCP_SPEED,
                        lost: Optional[Callable[[], bool]] = None) -> None:
        self.arm.move_linear(self._pose(pos, yaw), speed=speed, wait=False)
        self._wait(self._arm_idle, lost=lost)

    @property
    def _holding_min_width(self) -> float:
        # a gripper driver other than the sim's (its far end drives these fingers) has no such setting
        from .drivers import SimGripperConfig

        return getattr(self.gripper.config, "holding_min_width", SimGripperConfig().holding_min_width)

    def _holding(self) -> bool:
        st = self.gripper.get_state()
        return bool(st.holding) or (self.world.gripper.ctl.closing and st.width > self._holding_min_width)

    def _lost(self) -> bool:
        return self.world.gripper.ctl.width <= self._holding_min_width

    def _halt(self) -> None:
        self.arm.stop()
        self.gripper.stop()
        self.world.run_until(lambda: self._arm_idle() and self._gripper_idle(), timeout=1.5)

    # -- the run -----------------------------------------------------------------
    def run(self) -> SkillResult:
        with self.world.driving():
            try:
                return self._run()
            except _Cancelled:
                self._halt()
                return SkillResult.failure(ResultCode.CANCELLED, f"pick_and_place of {self.item} cancelled",
                                           phase=self.phases[-1][0] if self.phases else "start",
                                           sim_time=self.world.time)
            except SkillFailure as exc:
                self._halt()
                return SkillResult.failure(exc.code, str(exc), item=self.obj or self.item,
                                           phase=self.phases[-1][0] if self.phases else "start",
                                           sim_time=self.world.time)
            except (SafetyLimitError, IKError) as exc:
                self._halt()
                return SkillResult.failure(ResultCode.REJECTED, f"unreachable: {exc}", item=self.obj or self.item)

    def _run(self) -> SkillResult:
        import numpy as np

        from .tabletop import container_of

        w = self.world
        t0 = w.time
        src = resolve_container(w, self.source)
        dst = resolve_container(w, self.target)
        known = ", ".join(c.name for c in w.scene.containers)  # type: ignore[union-attr]
        if src is None:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"unknown source {self.source!r}; places: {known}")
        if dst is None:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"unknown target {self.target!r}; places: {known}")
        obj = resolve_item(w, self.item, src.name)
        if obj is None:
            kinds = sorted({o.kind for o in w.scene.objects})
            return SkillResult.failure(ResultCode.NOT_FOUND, f"no object called {self.item!r} in the workspace; "
                                                             f"objects: {', '.join(kinds)}")
        self.obj = obj
        self._phase("start", 0.0)
        # Perception snapshot: where the object is now (after any perturbation at start).
        if container_of(w, obj) != src.name:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"{obj} not found on the {src.name}", item=obj,
                                       sim_time=w.time)
        grasp = plan_grasp(w, obj)
        above = grasp.pos + np.array([0.0, 0.0, APPROACH_HEIGHT])

        self._phase("approach", 0.05)
        self.gripper.move_to(grasp.open_width, wait=False)
        self._move_joints_to(above, grasp.yaw)
        self._wait(self._gripper_idle)

        self._phase("descend", 0.2)
        self._move_linear_to(grasp.pos, grasp.yaw, speed=0.15)

        self._phase("grasp", 0.35)
        self.gripper.close(force=GRIP_FORCE, wait=False)
        self._wait(self._gripper_idle)
        w.run_for(0.1, cancel=self.cancel)
        if not self._holding():
            self._move_linear_to(above, grasp.yaw)
            raise SkillFailure(ResultCode.FAILED, f"grasp failed: the gripper closed on nothing where the {obj} was seen")

        self._phase("lift", 0.45)
        walls = max(c.floor + c.wall for c in w.scene.containers)  # type: ignore[union-attr]
        carry_z = max(above[2], walls + CARRY_CLEARANCE + grasp.bottom_offset)
        lift = np.array([grasp.pos[0], grasp.pos[1], carry_z])
        try:
            self._move_linear_to(lift, grasp.yaw, lost=self._lost)
            w.run_for(0.15, cancel=self.cancel)
            if self._lost():
                raise SkillFailure(ResultCode.FAILED, "lost")
        except SkillFailure as exc:
            if str(exc) == "lost":
                raise SkillFailure(ResultCode.FAILED, f"the {obj} slipped out of the gripper during the lift") from None
            raise

        self._phase("carry", 0.55)
        sx, sy = place_spot(w, dst, obj)
        place_yaw = math.atan2(sy, sx) - math.pi / 2 + _wrap(grasp.yaw - (math.atan2(grasp.pos[1], grasp.pos[0]) - math.pi / 2))
        over = np.array([sx, sy, carry_z])
        try:
            self._move_joints_to(over, place_yaw, lost=self._lost)
        except SkillFailure as exc:
            if str(exc) == "lost":
                raise SkillFailure(ResultCode.FAILED, f"the {obj} was lost from the gripper while carrying it") from None
            raise
        if self._lost():
            raise SkillFailure(ResultCode.FAILED, f"the {obj} was lost from the gripper while carrying it")

        self._phase("place", 0.75)
        release = np.array([sx, sy, dst.floor + grasp.bottom_offset + 0.012])
        try:
            self._move_linear_to(release, place_yaw, speed=0.15, lost=self._lost)
        except SkillFailure as exc:
            if str(exc) == "lost":
                raise SkillFailure(ResultCode.FAILED, f"the {obj} was lost from the gripper before it was placed") from None
            raise

        self._phase("release", 0.85)
        self.gripper.move_to(grasp.open_width, wait=False)
        self._wait(self._gripper_idle)
        w.run_for(0.1, cancel=self.cancel)

        self._phase("retreat", 0.92)
        self._move_linear_to(np.array([sx, sy, carry_z]), place_yaw)
        self.progress(1.0, "done")
        return SkillResult.success(f"placed the {obj} from the {src.name} into the {dst.name}", item=obj,
                                   source=src.name, target=dst.name, sim_duration=round(w.time - t0, 3),
                                   sim_time=round(w.time, 3))
