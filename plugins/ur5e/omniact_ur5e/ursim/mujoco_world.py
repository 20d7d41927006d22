"""The MuJoCo desk behind the emulator (``--world tabletop``): the arm follows
the controller's joint positions (UR's servo loop is stiff: the arm is
position-driven here), the fingers and the objects are physical. What it
gives the controller: collisions of the arm with the desk (a protective
stop), and where the fingers stop on an object (the gripper's OBJ and POS).

Frames: the simulation's arm base is ROS ``base_link``; the UR controller's
base frame is that frame turned 180 degrees about z, so a point (x, y, z) in
the simulation is (-x, -y, z) for the controller. Joint angles are the same.
The flange frames coincide (the same rotation); the simulation's ``tcp`` site
is 0.145 m along the flange's z (``setTcp([0, 0, 0.145, 0, 0, 0])``).
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

TO_CONTROLLER = np.diag([-1.0, -1.0, 1.0])  # sim base_link -> UR base (rotation by pi about z)


class MujocoDesk:
    MAX_DEVIATION = 0.1  # rad between the trajectory and the MuJoCo arm: blocked, a collision
    def __init__(self, seed: int = 0) -> None:
        import mujoco

        from omniact_sim_mujoco.world import SimWorld

        self.mujoco = mujoco
        self.world = SimWorld.tabletop(seed)
        w, m = self.world, self.world.model
        self.qadr = w.arm.ctl.qadr
        self.dadr = w.arm.ctl.dadr
        base = m.body("ur5e_base").id
        fingers = {m.body(f"finger_{s}").id for s in ("left", "right")} if _has_body(m, "finger_left") else set()
        self.arm_geoms: set[int] = set()
        self.robot_geoms: set[int] = set()
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if _descends(m, b, base):
                self.robot_geoms.add(g)
                if not any(_descends(m, b, f) for f in fingers):
                    self.arm_geoms.add(g)
        self._last_cmd: Optional[tuple[float, float]] = None
        self.collision = ""
        self.tracking_error = 0.0

    # -- stepping ------------------------------------------------------------------
    def step(self, q0: np.ndarray, q1: np.ndarray, dt: float) -> None:
        """Advance the desk by ``dt`` while the arm goes from ``q0`` to ``q1``
        (interpolated per physics step, so the fingers carry what they hold)."""
        w = self.world
        m, d = w.model, w.data
        with w.lock:
            n = max(1, round(dt / m.opt.timestep))
            qd = (q1 - q0) / (n * m.opt.timestep)
            for i in range(1, n + 1):
                q = q0 + (q1 - q0) * (i / n)
                d.ctrl[w.arm.ctl.act] = q
                w.gripper.ctl.update(float(d.time))
                self.mujoco.mj_step(m, d)
            self.tracking_error = float(np.max(np.abs(d.qpos[self.qadr] - q1)))
            self.collision = self._arm_collision()
            if not self.collision and self.tracking_error > self.MAX_DEVIATION:
                # What a UR sees when something blocks the arm: the joints fall behind the trajectory
                # while the tool touches something (servo lag alone, in free space, is no collision).
                touching = self._touching()
                if touching:
                    self.collision = (f"C153: collision detected, joint position deviation "
                                      f"{self.tracking_error:.2f} rad{touching}")

    def _touching(self) -> str:
        w = self.world
        m, d = w.model, w.data
        for i in range(d.ncon):
            c = d.contact[i]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if a in self.robot_geoms and b not in self.robot_geoms:
                    other = w.object_of_body(int(m.geom_bodyid[b])) or m.body(int(m.geom_bodyid[b])).name or "the desk"
                    return f" ({m.geom(a).name or 'the tool'} against {other})"
        return ""

    def actual_q(self) -> np.ndarray:
        with self.world.lock:
            return self.world.data.qpos[self.qadr].copy()

    def _arm_collision(self) -> str:
        w = self.world
        m, d = w.model, w.data
        for i in range(d.ncon):
            c = d.contact[i]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if a in self.arm_geoms and b not in self.robot_geoms and c.dist < -0.002:
                    other = w.object_of_body(int(m.geom_bodyid[b])) or m.body(int(m.geom_bodyid[b])).name or "the desk"
                    return f"C153: collision of {m.geom(a).name or 'an arm link'} with {other}"
        return ""

    # -- the fingers -------------------------------------------------------------------
    def command_fingers(self, width: float, force: float) -> None:
        if self._last_cmd == (width, force):
            return
        self._last_cmd = (width, force)
        with self.world.lock:
            self.world.gripper.ctl.command(width, force, float(self.world.data.time))

    def finger_width(self) -> float:
        return self.world.gripper.ctl.width

    def finger_speed(self) -> float:
        return self.world.gripper.ctl.speed

    def holding(self) -> Optional[str]:
        with self.world.lock:
            return self.world.gripper.held_object()

    # -- what tests may read (evaluation only) ------------------------------------------
    def items(self) -> list[dict[str, Any]]:
        w = self.world
        out = []
        with w.lock:
            for name in w.object_names():
                pos, _ = w.object_pose(name)
                out.append({"name": name, "position": (TO_CONTROLLER @ pos).round(4).tolist(), "where": w.where(name)})
        return out

    def close(self) -> None:
        self.world.close()


def _has_body(m: Any, name: str) -> bool:
    try:
        m.body(name)
        return True
    except KeyError:
        return False


def _descends(m: Any, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(m.body_parentid[body])
    return ancestor == 0


# -- what an integrator would measure once: the desk's camera and places, controller frame --

WIDTH, HEIGHT = 320, 240
#: the scene catalogue's colours (omniact_sim_mujoco's scene calibration lists them)
COLORS = {"pillbox": [242, 140, 26], "cup": [217, 51, 64]}


def desk_calibration(world: Any, camera: str = "front", width: int = WIDTH, height: int = HEIGHT) -> dict[str, Any]:
    """``[settings.calibrated_grasp]`` for the desk: intrinsics and camera_to_base
    from the MuJoCo camera model, turned into the UR controller's base frame, and
    the places (release points) of the tray, the basket and the table."""
    m, d = world.model, world.data
    cid = m.camera(camera).id
    rot = TO_CONTROLLER @ d.cam_xmat[cid].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])  # OpenCV camera axes
    pos = TO_CONTROLLER @ d.cam_xpos[cid]
    f = (height / 2) / math.tan(math.radians(float(m.cam_fovy[cid])) / 2)
    place = {c.name: c for c in world.scene.containers}
    tray, basket, table = place["tray"], place["basket"], place["table"]
    return {
        "camera": camera,
        "intrinsics": {"fx": f, "fy": f, "cx": width / 2, "cy": height / 2},
        "camera_to_base": [list(rot[i]) + [float(pos[i])] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]],
        "surface_z": 0.06,  # where the ray through a cup's visible centroid meets the cup's axis
        "grasp_z": 0.04,
        "approach_height": 0.1,
        "lift_height": 0.2,
        "tool_rotation": (math.pi, 0.0, 0.0),
        "grip_force": 60.0,
        "places": {"table": {"x": -table.x, "y": -table.y, "z": 0.06, "radius": 0.3},
                   "tray": {"x": -tray.x, "y": -tray.y, "z": 0.07, "radius": 0.15},
                   "basket": {"x": -basket.x, "y": -basket.y, "z": 0.11, "radius": 0.15}},
    }


#: The arm as the emulated desk needs it: the sim's TCP and the 2F-85's payload, a box around the desk.
DESK_ARM = {"tcp": (0.0, 0.0, 0.145, 0.0, 0.0, 0.0), "payload": 0.925,
            "limits": {"workspace": {"min": (-0.8, -0.7, 0.0), "max": (0.8, 0.7, 0.8)}}}


def desk_devices(sim: Any, world: Any, *, cameras: tuple[str, ...] = ("front", "side"), width: int = WIDTH,
                 height: int = HEIGHT, **arm_options: Any) -> dict[str, Any]:
    """``ur5e.arm`` and ``ur5e.robotiq_2f85`` on an emulator started with ``--world tabletop``,
    and sim cameras on ``world`` (a copy of the same seeded desk, rendered in this process)."""
    from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig

    from ..arm import UR5eArm, UR5eConfig
    from ..robotiq import Robotiq2F85, Robotiq2F85Config

    arm = UR5eArm(UR5eConfig(host=sim.host, **{**DESK_ARM, **arm_options}), name="arm")
    gripper = Robotiq2F85(Robotiq2F85Config(host=sim.host, port=sim.ports["urcap"]), name="gripper")
    cams = {c: SimCamera(SimCameraConfig(camera=c, width=width, height=height), name=c, world=world) for c in cameras}
    return {"arm": arm, "gripper": gripper, **cams}
