"""MJCF fragments shared by both scenes: object geometry, cameras, common
options. Strings only; nothing here imports mujoco."""

from __future__ import annotations

import math
from typing import Sequence

from .scene import ObjectKind, ObjectSpec

# Contact groups: world/objects collide with everything; robot links collide
# with the world and objects but not with each other.
WORLD_CONTACT = 'contype="1" conaffinity="1"'
ROBOT_CONTACT = 'contype="2" conaffinity="1"'
VISUAL_ONLY = 'contype="0" conaffinity="0" group="1"'

# Grasp-relevant surfaces: elliptic cones with torsional friction (condim 4).
OBJECT_FRICTION = 'friction="1.0 0.01 0.0005" condim="4"'

# Shadows off (ENVIRONMENT.md: shadow maps dominate the CPU render cost).
VISUAL_BLOCK = """
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="1280" offheight="960" fovy="50"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
    <map znear="0.01" zfar="60"/>
  </visual>
"""


def fmt(values: Sequence[float]) -> str:
    return " ".join(f"{v:.5g}" for v in values)


def look_at(pos: Sequence[float], target: Sequence[float]) -> str:
    """``xyaxes`` for a camera at ``pos`` looking at ``target`` (world up = +z)."""
    f = [t - p for p, t in zip(pos, target)]
    n = math.sqrt(sum(c * c for c in f))
    f = [c / n for c in f]
    right = [f[1], -f[0], 0.0]  # f x up
    rn = math.hypot(right[0], right[1])
    if rn < 1e-9:  # looking straight down: pick +x as right
        right = [1.0, 0.0, 0.0]
    else:
        right = [c / rn for c in right]
    up = [right[1] * f[2] - right[2] * f[1], right[2] * f[0] - right[0] * f[2], right[0] * f[1] - right[1] * f[0]]
    return fmt(right + up)


def object_geoms(name: str, g: ObjectKind, rgba: Sequence[float]) -> str:
    """Geoms of one object in its body frame (origin at its centre)."""
    c = fmt(rgba)
    mass = g.mass
    pre = f'name="obj:{name}'
    if g.shape == "box":
        sx, sy, sz = g.size
        geoms = [f'<geom {pre}" type="box" size="{fmt(g.size)}" rgba="{c}" mass="{mass}" {OBJECT_FRICTION}/>']
        # A label stripe so the class is recognisable in frames.
        geoms.append(f'<geom {pre}/label" type="box" size="{fmt((sx * 0.6, sy * 0.7, 0.0008))}" '
                     f'pos="0 0 {sz:.5g}" rgba="0.97 0.97 0.97 1" {VISUAL_ONLY}/>')
        return "\n".join(geoms)
    if g.shape == "cylinder":
        return f'<geom {pre}" type="cylinder" size="{fmt(g.size)}" rgba="{c}" mass="{mass}" {OBJECT_FRICTION}/>'
    if g.shape == "vessel":
        r, h = g.size
        wall = 0.003
        n = 12
        half_t = r * math.tan(math.pi / n) + 0.0008
        geoms = [f'<geom {pre}/bottom" type="cylinder" size="{r - 0.002:.5g} 0.004" pos="0 0 {-h + 0.004:.5g}" '
                 f'rgba="{c}" mass="{mass * 0.3:.5g}" {OBJECT_FRICTION}/>']
        for i in range(n):
            a = 2 * math.pi * i / n
            x, y = (r - wall) * math.cos(a), (r - wall) * math.sin(a)
            qw, qz = math.cos(a / 2), math.sin(a / 2)
            # Walls stop just above the table so only the bottom disc touches it (fewer contacts).
            geoms.append(f'<geom {pre}/wall{i}" type="box" size="{wall:.5g} {half_t:.5g} {h - 0.003:.5g}" pos="{x:.5g} {y:.5g} 0.003" '
                         f'quat="{qw:.5g} 0 0 {qz:.5g}" rgba="{c}" mass="{mass * 0.7 / n:.5g}" {OBJECT_FRICTION}/>')
        return "\n".join(geoms)
    if g.shape == "bottle":
        r, h = g.size
        return "\n".join([
            f'<geom {pre}" type="cylinder" size="{r} {h}" rgba="{c}" mass="{mass * 0.9:.5g}" {OBJECT_FRICTION}/>',
            f'<geom {pre}/neck" type="cylinder" size="{r * 0.45:.5g} 0.015" pos="0 0 {h + 0.015:.5g}" rgba="{c}" '
            f'mass="{mass * 0.07:.5g}" {OBJECT_FRICTION}/>',
            f'<geom {pre}/cap" type="cylinder" size="{r * 0.5:.5g} 0.008" pos="0 0 {h + 0.038:.5g}" '
            f'rgba="0.95 0.95 0.95 1" mass="{mass * 0.03:.5g}" {OBJECT_FRICTION}/>',
            f'<geom {pre}/label" type="cylinder" size="{r + 0.0008:.5g} {h * 0.35:.5g}" rgba="0.95 0.95 0.95 1" '
            f'{VISUAL_ONLY}/>',
        ])
    if g.shape == "umbrella":
        r, h = g.size
        # Closed umbrella standing on its tip: shaft, furled canopy, J handle.
        return "\n".join([
            f'<geom {pre}/tip" type="cylinder" size="0.008 0.05" pos="0 0 {-h + 0.05:.5g}" rgba="0.1 0.1 0.1 1" '
            f'mass="{mass * 0.3:.5g}" {OBJECT_FRICTION}/>',
            f'<geom {pre}" type="capsule" size="{r:.5g} {h * 0.55:.5g}" pos="0 0 {-h * 0.05:.5g}" rgba="{c}" '
            f'mass="{mass * 0.5:.5g}" {OBJECT_FRICTION}/>',
            f'<geom {pre}/shaft" type="cylinder" size="0.008 0.12" pos="0 0 {h * 0.62:.5g}" rgba="0.2 0.2 0.2 1" '
            f'mass="{mass * 0.1:.5g}" {OBJECT_FRICTION}/>',
            f'<geom {pre}/handle" type="capsule" size="0.014 0.05" pos="0.04 0 {h - 0.01:.5g}" quat="0.7071 0 0.7071 0" '
            f'rgba="0.4 0.22 0.1 1" mass="{mass * 0.1:.5g}" {OBJECT_FRICTION}/>',
        ])
    raise ValueError(f"unknown object shape {g.shape!r}")


def object_body(obj: ObjectSpec, z: float) -> str:
    g = obj.geometry
    qw, qz = math.cos(obj.yaw / 2), math.sin(obj.yaw / 2)
    return (f'<body name="obj:{obj.name}" pos="{obj.x:.5g} {obj.y:.5g} {z:.5g}" quat="{qw:.5g} 0 0 {qz:.5g}">\n'
            f'  <freejoint name="obj:{obj.name}"/>\n'
            f'  {object_geoms(obj.name, g, obj.color)}\n'
            f'</body>')


def object_base_offset(obj: ObjectSpec) -> float:
    """Height of the body origin above the surface it stands on."""
    g = obj.geometry
    if g.shape == "umbrella":
        return g.size[1]
    return g.half_height


def camera(name: str, pos: Sequence[float], target: Sequence[float], fovy: float) -> str:
    return f'<camera name="{name}" pos="{fmt(pos)}" xyaxes="{look_at(pos, target)}" fovy="{fovy:.4g}"/>'
