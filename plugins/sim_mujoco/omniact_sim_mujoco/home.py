"""The home rig: the wheeled base's waypoint follower with obstacle sensing,
plus the geometric queries the oracle uses (which furniture an object is on,
where the base is)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, Optional

from omniact_sdk.hal import NavStatus, Pose2D

from .controllers import Controller
from .mjcf_home import BASE_RADIUS, OBSTACLE_PARK
from .navigation import OccupancyGrid
from .world import SimWorld

if TYPE_CHECKING:
    from .scene import HomeScene


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class BaseRig(Controller):
    """Drives the base along planned waypoints: turn toward the next one, drive,
    turn to the goal heading. Rays ahead detect obstacles the map does not
    know; the base then stops, marks them and replans, or reports BLOCKED."""

    ACCEL = 0.8  # m/s^2
    TURN_RATE = 1.2  # rad/s
    SENSE_RANGE = 0.55  # m from the base's rim
    STALL_TIME = 1.0  # s without progress while commanded to move

    def __init__(self, world: "SimWorld") -> None:
        import numpy as np

        self.world = world
        m = world.model
        self.scene: "HomeScene" = world.scene  # type: ignore[assignment]
        self.grid = OccupancyGrid(self.scene, robot_radius=BASE_RADIUS)
        self.qadr = np.array([m.joint(n).qposadr[0] for n in ("base_x", "base_y", "base_yaw")])
        self.dadr = np.array([m.joint(n).dofadr[0] for n in ("base_x", "base_y", "base_yaw")])
        self.act = np.array([m.actuator(n).id for n in ("base_x", "base_y", "base_yaw")])
        self.body = m.body("base").id
        self.status = NavStatus.IDLE
        self.target: Optional[str] = None
        self.goal: Optional[Pose2D] = None
        self.message = ""
        self.waypoints: list[tuple[float, float]] = []
        self.max_speed = 0.6
        self.v = 0.0
        self.active = False
        self.distance = 0.0
        self._last_xy: Optional[tuple[float, float]] = None
        self._stall_since: Optional[float] = None
        self._tick = 0
        self.replans = 0

    def reset(self, pose: Pose2D) -> None:
        d = self.world.data
        d.qpos[self.qadr] = (pose.x, pose.y, pose.theta)
        d.qvel[self.dadr] = 0.0
        d.ctrl[self.act] = 0.0

    def pose2d(self) -> Pose2D:
        x, y, th = (float(v) for v in self.world.data.qpos[self.qadr])
        return Pose2D(x=x, y=y, theta=_wrap(th))

    # -- commands (under the world lock) --------------------------------------------
    def go_to(self, name: str, goal: Pose2D, max_speed: float) -> None:
        with self.world.lock:
            self.target, self.goal, self.max_speed = name, goal, max_speed
            self.replans = 0
            self.distance = 0.0
            self._last_xy = None
            self._stall_since = None
            self.grid.clear_obstacles()
            if not self._plan():
                self.status = NavStatus.BLOCKED
                self.message = f"no path to {name} on the map"
                self.active = False
                return
            self.status = NavStatus.MOVING
            self.message = f"driving to {name}"
            self.active = True

    def cancel(self) -> None:
        with self.world.lock:
            if self.status is NavStatus.MOVING:
                self.status = NavStatus.CANCELLED
                self.message = f"cancelled on the way to {self.target}"
            self.waypoints = []
            self.world.data.ctrl[self.act] = 0.0
            self.v = 0.0

    def _plan(self) -> bool:
        p = self.pose2d()
        assert self.goal is not None
        path = self.grid.plan((p.x, p.y), (self.goal.x, self.goal.y))
        if path is None:
            return False
        self.waypoints = path[1:]
        return True

    # -- control tick ------------------------------------------------------------------
    def update(self, t: float) -> None:
        if not self.active:
            return
        d = self.world.data
        if self.status is not NavStatus.MOVING:
            # Braking after cancel/blocked: done when the base is still.
            d.ctrl[self.act] = 0.0
            if float(abs(d.qvel[self.dadr]).max()) < 0.01:
                self.active = False
            return
        dt = self.world.control_dt
        p = self.pose2d()
        self._tick += 1
        if self._last_xy is not None:
            self.distance += math.dist(self._last_xy, (p.x, p.y))
        self._last_xy = (p.x, p.y)
        if self._tick % 3 == 0 and self._sense_obstacle(p):
            return
        if self.waypoints:
            wx, wy = self.waypoints[0]
            dist = math.hypot(wx - p.x, wy - p.y)
            last = len(self.waypoints) == 1
            if dist < (0.04 if last else 0.12):
                self.waypoints.pop(0)
                return
            heading = math.atan2(wy - p.y, wx - p.x)
            err = _wrap(heading - p.theta)
            w = max(-self.TURN_RATE, min(self.TURN_RATE, 3.0 * err))
            # Slow down to turn in place; ease into the last waypoint.
            v_goal = 0.0 if abs(err) > 0.6 else self.max_speed * max(0.0, 1.0 - abs(err) / 0.6)
            if last:
                v_goal = min(v_goal, 1.2 * dist + 0.03)
            self.v = v_goal if v_goal < self.v else min(v_goal, self.v + self.ACCEL * dt)
            self._command(self.v, w, p.theta)
            self._check_stall(t, p)
            return
        # At the goal point: turn to the goal heading.
        assert self.goal is not None
        err = _wrap(self.goal.theta - p.theta)
        if abs(err) < 0.03:
            d.ctrl[self.act] = 0.0
            self.status = NavStatus.ARRIVED
            self.message = f"arrived at {self.target}"
            return
        self._command(0.0, max(-self.TURN_RATE, min(self.TURN_RATE, 3.0 * err)), p.theta)

    def _command(self, v: float, w: float, theta: float) -> None:
        d = self.world.data
        d.ctrl[self.act[0]] = v * math.cos(theta)
        d.ctrl[self.act[1]] = v * math.sin(theta)
        d.ctrl[self.act[2]] = w

    def _check_stall(self, t: float, p: Pose2D) -> None:
        speed = float(math.hypot(*self.world.data.qvel[self.dadr[:2]]))
        if self.v > 0.1 and speed < 0.02:
            if self._stall_since is None:
                self._stall_since = t
            elif t - self._stall_since > self.STALL_TIME:
                self._blocked(f"bumped into something at ({p.x:.2f}, {p.y:.2f}) on the way to {self.target}")
        else:
            self._stall_since = None

    def _blocked(self, why: str) -> None:
        self.status = NavStatus.BLOCKED
        self.message = why
        self.waypoints = []
        self.v = 0.0
        self.world.data.ctrl[self.act] = 0.0

    def _sense_obstacle(self, p: Pose2D) -> bool:
        """Cast 7 rays ahead at bumper height; a hit the map does not explain is
        an obstacle: stop, mark it and replan (BLOCKED when no path is left)."""
        import mujoco
        import numpy as np

        if self.v < 0.02 and self.waypoints:
            wx, wy = self.waypoints[0]
            look = math.atan2(wy - p.y, wx - p.x)
        else:
            look = p.theta
        m, d = self.world.model, self.world.data
        geomid = np.zeros(1, dtype=np.int32)
        for off in (-0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6):
            a = look + off
            direction = np.array([math.cos(a), math.sin(a), 0.0])
            origin = np.array([p.x, p.y, 0.25]) + BASE_RADIUS * direction
            dist = mujoco.mj_ray(m, d, origin, direction, None, 1, self.body, geomid)
            if dist < 0 or dist > self.SENSE_RANGE:
                continue
            hx, hy = origin[0] + dist * direction[0], origin[1] + dist * direction[1]
            if self.grid.known_occupied(hx, hy):
                continue
            self.grid.add_obstacle(hx, hy, 0.15)
            self.world.data.ctrl[self.act] = 0.0
            self.v = 0.0
            self.replans += 1
            if self.replans > 12 or not self._plan():
                self._blocked(f"path to {self.target} blocked by an obstacle at ({hx:.2f}, {hy:.2f})")
            return True
        return False


def attach_home(world: "SimWorld") -> None:
    rig = BaseRig(world)
    p = world.scene.place(world.scene.base_start)  # type: ignore[union-attr]
    rig.reset(Pose2D(x=p.x, y=p.y, theta=p.theta))
    world.base = rig
    world.controllers.append(rig)


def place_obstacle(world: "SimWorld", xy: tuple[float, float]) -> None:
    import mujoco

    m, d = world.model, world.data
    mocap = m.body("obstacle").mocapid[0]
    d.mocap_pos[mocap] = (xy[0], xy[1], 0.3)
    mujoco.mj_forward(m, d)


def clear_obstacle(world: "SimWorld") -> None:
    place_obstacle(world, OBSTACLE_PARK)


def room_of(scene: "HomeScene", x: float, y: float) -> Optional[str]:
    for r in scene.rooms:
        if r.x0 <= x <= r.x1 and r.y0 <= y <= r.y1:
            return r.name
    return None


def support_of(world: "SimWorld", name: str) -> str:
    """The furniture object ``name`` rests on (true state), ``floor`` or ``removed``."""
    scene: "HomeScene" = world.scene  # type: ignore[assignment]
    pos, _ = world.object_pose(name)
    x, y, z = (float(v) for v in pos)
    if room_of(scene, x, y) is None:
        return "removed"
    for f in scene.furniture:
        hx, hy, hz = f.half
        if abs(x - f.x) <= hx + 0.02 and abs(y - f.y) <= hy + 0.02 and z > 0.02:
            return f.name
    return "floor"


def base_truth(world: "SimWorld") -> "object":
    from .oracle import BaseTruth

    rig: BaseRig = world.base
    p = rig.pose2d()
    scene: "HomeScene" = world.scene  # type: ignore[assignment]
    near = min(scene.places, key=lambda q: math.hypot(q.x - p.x, q.y - p.y))
    place = near.name if math.hypot(near.x - p.x, near.y - p.y) <= 0.35 else None
    return BaseTruth(x=round(p.x, 4), y=round(p.y, 4), theta=round(p.theta, 4), room=room_of(scene, p.x, p.y),
                     place=place, status=rig.status.value)


class HomeWorld(SimWorld):
    """The multi-room home: the wheeled base, its camera, furniture and doorways."""

    kind: ClassVar[str] = "home"
    scene: "HomeScene"

    def _model_xml(self) -> str:
        from .mjcf_home import home_xml

        return home_xml(self.scene)

    def _attach_rig(self) -> None:
        attach_home(self)

    def where(self, name: str) -> str:
        return support_of(self, name)

    def base_truth(self) -> Any:
        return base_truth(self)

    def parking_spot(self, index: int) -> tuple[float, float, float]:
        return (-4.0 + 0.4 * index, -4.0, 0.5)

    def perturb_block_corridor(self, target: str, magnitude: Optional[float]) -> tuple[str, str]:
        """An obstacle appears in a doorway: the named one, or the one on the base's remaining route."""
        corridors = self.scene.corridors
        name = target if target in corridors else self._corridor_on_route()
        if not name or name not in corridors:
            raise LookupError(f"unknown corridor {name!r}; corridors: {', '.join(corridors)}")
        place_obstacle(self, corridors[name])
        return name, f"obstacle placed in {name} at {corridors[name]}"

    def _corridor_on_route(self) -> str:
        """The doorway nearest the base's remaining route (the first one if idle)."""
        corridors = self.scene.corridors
        rig = self.base
        route = [(rig.pose2d().x, rig.pose2d().y)] + list(rig.waypoints) if rig is not None else []
        if len(route) < 2:
            return next(iter(corridors), "")

        def gap(c: tuple[float, float]) -> float:
            return min(_seg_dist(c, a, b) for a, b in zip(route, route[1:]))

        return min(corridors, key=lambda n: gap(corridors[n]))


def _seg_dist(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    n = dx * dx + dy * dy
    t = 0.0 if n == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / n))
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy)
