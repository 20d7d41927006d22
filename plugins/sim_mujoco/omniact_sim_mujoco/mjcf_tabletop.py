"""MJCF for the UR5e tabletop workspace, generated from a :class:`TabletopScene`."""

from __future__ import annotations

from .mjcf_parts import VISUAL_BLOCK, VISUAL_ONLY, WORLD_CONTACT, camera, fmt, object_base_offset, object_body
from .mjcf_ur5e import arm_actuators, arm_body
from .scene import ContainerSpec, TabletopScene

#: Where removed objects are parked: on the floor, out of every camera's view.
PARKING = (-3.0, -3.0)


def container_body(c: ContainerSpec) -> str:
    rgba = fmt(c.rgba)
    parts = [f'<body name="cont:{c.name}" pos="{c.x:.5g} {c.y:.5g} 0">']
    if c.kind == "area":
        # A marked mat on the table: visual only, objects stand on the table.
        parts.append(f'<geom name="cont:{c.name}" type="box" size="{c.half_x:.5g} {c.half_y:.5g} 0.0006" '
                     f'pos="0 0 0.0006" rgba="{rgba}" {VISUAL_ONLY}/>')
    else:
        t = 0.006  # wall thickness
        parts.append(f'<geom name="cont:{c.name}" type="box" size="{c.half_x + t:.5g} {c.half_y + t:.5g} {c.floor / 2:.5g}" '
                     f'pos="0 0 {c.floor / 2:.5g}" rgba="{rgba}" {WORLD_CONTACT}/>')
        h = c.wall / 2
        z = c.floor + h
        for i, (x, y, sx, sy) in enumerate((
            (c.half_x + t / 2, 0, t / 2, c.half_y + t), (-c.half_x - t / 2, 0, t / 2, c.half_y + t),
            (0, c.half_y + t / 2, c.half_x + t, t / 2), (0, -c.half_y - t / 2, c.half_x + t, t / 2),
        )):
            parts.append(f'<geom name="cont:{c.name}/wall{i}" type="box" size="{sx:.5g} {sy:.5g} {h:.5g}" '
                         f'pos="{x:.5g} {y:.5g} {z:.5g}" rgba="{rgba}" {WORLD_CONTACT}/>')
    parts.append("</body>")
    return "\n".join(parts)


def surface_height(scene: TabletopScene, support: str) -> float:
    c = scene.container(support)
    return c.floor if c.kind != "area" else 0.0


def tabletop_xml(scene: TabletopScene) -> str:
    tx, ty = scene.table_center
    hx, hy = scene.table_half
    th = scene.table_height
    legs = "\n".join(
        f'<geom type="box" size="0.03 0.03 {(th - 0.04) / 2:.4g}" pos="{tx + sx * (hx - 0.06):.4g} {ty + sy * (hy - 0.06):.4g} '
        f'{-0.04 - (th - 0.04) / 2:.4g}" rgba="0.35 0.25 0.18 1" {VISUAL_ONLY}/>'
        for sx in (-1, 1) for sy in (-1, 1))
    objects = "\n".join(
        object_body(o, surface_height(scene, o.support) + object_base_offset(o) + 0.001) for o in scene.objects)
    containers = "\n".join(container_body(c) for c in scene.containers)
    cams = "\n".join(camera(c.name, c.pos, c.target, c.fovy) for c in scene.cameras)
    return f"""<mujoco model="omniact_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10" integrator="implicitfast"/>
  {VISUAL_BLOCK}
  <default>
    <joint armature="0.1" damping="1"/>
    <geom solref="0.005 1"/>
  </default>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.42 0.42 0.45" rgb2="0.36 0.36 0.39" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="6 6"/>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.78 0.66 0.5" width="16" height="16"/>
    <material name="table" texture="wood" rgba="0.8 0.68 0.52 1"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.85 0.88 0.92" rgb2="0.6 0.62 0.66" width="64" height="64"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.6 -0.4 2.2" dir="-0.2 0.2 -1" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1" castshadow="false"/>
    <light name="fill" pos="-0.6 0.8 2.0" dir="0.3 -0.3 -1" diffuse="0.25 0.25 0.25" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="6 6 0.1" pos="0 0 {-th:.4g}" material="floor" {WORLD_CONTACT}/>
    <geom name="table" type="box" size="{hx} {hy} 0.02" pos="{tx} {ty} -0.02" material="table" {WORLD_CONTACT}/>
    {legs}
    <geom type="box" size="0.12 0.12 0.004" pos="0 0 0.004" rgba="0.25 0.25 0.27 1" {VISUAL_ONLY}/>
    {arm_body()}
    {containers}
    {objects}
    {cams}
  </worldbody>
  <actuator>
    {arm_actuators()}
  </actuator>
</mujoco>
"""
