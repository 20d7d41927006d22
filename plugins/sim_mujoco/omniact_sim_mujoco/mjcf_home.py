"""MJCF for the multi-room home with a wheeled base, generated from a :class:`HomeScene`."""

from __future__ import annotations

import math

from .mjcf_parts import VISUAL_BLOCK, VISUAL_ONLY, WORLD_CONTACT, camera, fmt, look_at, object_base_offset, object_body
from .scene import FurnitureSpec, HomeScene

WALL_T = 0.08  # wall thickness
BASE_RADIUS = 0.24
OBSTACLE_PARK = (-8.0, -8.0)


def wall_segments(scene: HomeScene) -> list[tuple[float, float, float, float, bool]]:
    """Wall pieces (x0, y0, x1, y1, is_door_panel): room outlines merged per
    line, with interior doorways cut out and exterior doors drawn as panels."""
    ex0, ey0, ex1, ey1 = scene.extent
    lines: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for r in scene.rooms:
        for key, a, b in ((("h", r.y0), r.x0, r.x1), (("h", r.y1), r.x0, r.x1),
                          (("v", r.x0), r.y0, r.y1), (("v", r.x1), r.y0, r.y1)):
            lines.setdefault((key[0], round(key[1], 4)), []).append((a, b))
    out: list[tuple[float, float, float, float, bool]] = []
    for (orient, c), spans in lines.items():
        spans.sort()
        merged: list[list[float]] = []
        for a, b in spans:
            if merged and a <= merged[-1][1] + 1e-6:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        exterior = (orient == "h" and c in (round(ey0, 4), round(ey1, 4))) or \
                   (orient == "v" and c in (round(ex0, 4), round(ex1, 4)))
        cuts = []
        for dx0, dy0, dx1, dy1 in scene.doors:
            if orient == "h" and abs(dy0 - c) < 1e-6 and abs(dy1 - c) < 1e-6:
                cuts.append((min(dx0, dx1), max(dx0, dx1)))
            if orient == "v" and abs(dx0 - c) < 1e-6 and abs(dx1 - c) < 1e-6:
                cuts.append((min(dy0, dy1), max(dy0, dy1)))
        for a, b in merged:
            pieces = [(a, b)]
            for ca, cb in cuts:
                nxt = []
                for pa, pb in pieces:
                    if cb <= pa or ca >= pb:
                        nxt.append((pa, pb))
                        continue
                    if ca > pa:
                        nxt.append((pa, ca))
                    if cb < pb:
                        nxt.append((cb, pb))
                    if exterior:
                        out.append(_seg(orient, c, max(ca, pa), min(cb, pb), True))
                pieces = nxt
            out.extend(_seg(orient, c, pa, pb, False) for pa, pb in pieces if pb - pa > 1e-6)
    return out


def _seg(orient: str, c: float, a: float, b: float, door: bool) -> tuple[float, float, float, float, bool]:
    return (a, c, b, c, door) if orient == "h" else (c, a, c, b, door)


def _box(name: str, pos: tuple[float, float, float], half: tuple[float, float, float], rgba: str,
         contact: str = WORLD_CONTACT) -> str:
    return f'<geom name="{name}" type="box" size="{fmt(half)}" pos="{fmt(pos)}" rgba="{rgba}" {contact}/>'


def furniture_xml(f: FurnitureSpec, scene: HomeScene) -> str:
    c = fmt(f.rgba)
    hx, hy, hz = f.half
    parts = [f'<body name="furn:{f.name}" pos="{f.x:.4g} {f.y:.4g} 0">']
    if f.kind == "stand":
        t = 0.012
        parts.append(_box(f"furn:{f.name}", (0, 0, 0.01), (hx, hy, 0.01), c))
        for i, (x, y, sx, sy) in enumerate(((hx - t, 0, t, hy), (-hx + t, 0, t, hy), (0, hy - t, hx, t), (0, -hy + t, hx, t))):
            parts.append(_box(f"furn:{f.name}/w{i}", (x, y, hz), (sx, sy, hz), c))
    elif f.kind == "plant":
        parts.append(f'<geom name="furn:{f.name}" type="cylinder" size="{hx * 0.7:.3g} 0.15" pos="0 0 0.15" '
                     f'rgba="0.55 0.3 0.2 1" {WORLD_CONTACT}/>')
        parts.append(f'<geom type="sphere" size="{hx * 1.3:.3g}" pos="0 0 {0.3 + hx:.3g}" rgba="{c}" {VISUAL_ONLY}/>')
        parts.append(f'<geom type="sphere" size="{hx:.3g}" pos="0.05 0.05 {0.45 + 1.6 * hx:.3g}" rgba="0.25 0.62 0.3 1" '
                     f'{VISUAL_ONLY}/>')
    elif f.kind == "sofa":
        parts.append(_box(f"furn:{f.name}", (0, 0, hz), (hx, hy, hz), c))
        # Backrest and arms on the side nearest a wall.
        ex0, ey0, ex1, ey1 = scene.extent
        sides = {"-y": f.y - ey0, "+y": ey1 - f.y, "-x": f.x - ex0, "+x": ex1 - f.x}
        side = min(sides, key=sides.get)  # type: ignore[arg-type]
        back = 0.09
        if side in ("-y", "+y"):
            s = -1 if side == "-y" else 1
            parts.append(_box(f"furn:{f.name}/back", (0, s * (hy - back), 2 * hz + 0.2), (hx, back, 0.2), c))
            for a in (-1, 1):
                parts.append(_box(f"furn:{f.name}/arm{a}", (a * (hx - 0.07), 0, 2 * hz + 0.08), (0.07, hy, 0.08), c))
        else:
            s = -1 if side == "-x" else 1
            parts.append(_box(f"furn:{f.name}/back", (s * (hx - back), 0, 2 * hz + 0.2), (back, hy, 0.2), c))
        parts.append(_box(f"furn:{f.name}/cushion", (0, 0, 2 * hz + 0.005), (hx * 0.92, hy * 0.85, 0.005),
                          "0.85 0.85 0.8 1", VISUAL_ONLY))
    elif f.kind == "robot":
        parts.append(_box(f"furn:{f.name}", (0, 0, hz), (hx, hy, hz), c))
        z = 2 * hz
        parts.append(f'<geom type="capsule" fromto="0 0 {z + 0.45:.3g} 0 0 {z:.3g}" size="0.055" rgba="0.78 0.8 0.82 1" {VISUAL_ONLY}/>')
        parts.append(f'<geom type="capsule" fromto="0 0 {z + 0.45:.3g} 0 -0.35 {z + 0.55:.3g}" size="0.045" '
                     f'rgba="0.78 0.8 0.82 1" {VISUAL_ONLY}/>')
        parts.append(f'<geom type="capsule" fromto="0 -0.35 {z + 0.55:.3g} 0 -0.4 {z + 0.3:.3g}" size="0.035" '
                     f'rgba="0.45 0.65 0.85 1" {VISUAL_ONLY}/>')
    else:
        parts.append(_box(f"furn:{f.name}", (0, 0, hz), (hx, hy, hz), c))
    parts.append("</body>")
    return "\n".join(parts)


def base_xml(scene: HomeScene) -> str:
    cam_pos = (0.14, 0.0, 1.12)
    pitch = math.radians(28)
    cam_target = (cam_pos[0] + math.cos(pitch), 0.0, cam_pos[2] - math.sin(pitch))
    c = WORLD_CONTACT
    return f"""
<body name="base" pos="0 0 0">
  <joint name="base_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
  <joint name="base_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
  <joint name="base_yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
  <inertial pos="0 0 0.3" mass="40" diaginertia="1.2 1.2 1.0"/>
  <geom name="base/body" type="cylinder" size="{BASE_RADIUS} 0.14" pos="0 0 0.2" rgba="0.93 0.93 0.95 1" {c}/>
  <geom type="cylinder" size="{BASE_RADIUS + 0.005:.3g} 0.03" pos="0 0 0.08" rgba="0.2 0.2 0.22 1" {VISUAL_ONLY}/>
  <geom name="base/column" type="cylinder" size="0.07 0.3" pos="0 0 0.65" rgba="0.93 0.93 0.95 1" {c}/>
  <geom type="cylinder" size="0.2 0.012" pos="0 0 0.62" rgba="0.85 0.55 0.2 1" {VISUAL_ONLY}/>
  <geom name="base/head" type="box" size="0.1 0.16 0.1" pos="0 0 1.05" rgba="0.93 0.93 0.95 1" {c}/>
  <geom type="box" size="0.005 0.12 0.06" pos="0.1 0 1.06" rgba="0.1 0.3 0.5 1" {VISUAL_ONLY}/>
  <geom type="box" size="0.02 0.04 0.01" pos="{BASE_RADIUS - 0.01:.3g} 0 0.35" rgba="0.1 0.8 0.3 1" {VISUAL_ONLY}/>
  <camera name="base_camera" pos="{fmt(cam_pos)}" xyaxes="{look_at(cam_pos, cam_target)}" fovy="65"/>
</body>"""


def home_xml(scene: HomeScene) -> str:
    ex0, ey0, ex1, ey1 = scene.extent
    cx, cy = (ex0 + ex1) / 2, (ey0 + ey1) / 2
    h = scene.wall_height
    floors = "\n".join(
        f'<geom type="box" size="{(r.x1 - r.x0) / 2:.4g} {(r.y1 - r.y0) / 2:.4g} 0.002" '
        f'pos="{(r.x0 + r.x1) / 2:.4g} {(r.y0 + r.y1) / 2:.4g} 0.002" rgba="{fmt(r.floor_rgba)}" {VISUAL_ONLY}/>'
        for r in scene.rooms)
    walls = []
    for i, (x0, y0, x1, y1, door) in enumerate(wall_segments(scene)):
        hx = max(abs(x1 - x0) / 2, WALL_T / 2) + (WALL_T / 2 if y0 == y1 else 0)
        hy = max(abs(y1 - y0) / 2, WALL_T / 2) + (WALL_T / 2 if x0 == x1 else 0)
        rgba = "0.45 0.3 0.18 1" if door else "0.92 0.9 0.85 1"
        if door:  # a panel a little thinner than the wall, so the two never share a face
            hx, hy = (hx - 0.045, hy - 0.01) if y0 == y1 else (hx - 0.01, hy - 0.045)
        hz = h / 2 if not door else min(h, 1.1) / 2
        walls.append(_box(f"wall{i}", ((x0 + x1) / 2, (y0 + y1) / 2, hz), (hx, hy, hz), rgba))
    furniture = "\n".join(furniture_xml(f, scene) for f in scene.furniture)
    objects = []
    for o in scene.objects:
        f = scene.furniture_named(o.support)
        top = 0.02 if f.kind == "stand" else 2 * f.half[2]
        objects.append(object_body(o, top + object_base_offset(o) + 0.002))
    lights = "\n".join(
        f'<light pos="{(r.x0 + r.x1) / 2:.3g} {(r.y0 + r.y1) / 2:.3g} 2.6" dir="0 0 -1" diffuse="0.32 0.32 0.3" '
        f'specular="0 0 0" castshadow="false" attenuation="1 0 0"/>' for r in scene.rooms)
    return f"""<mujoco model="omniact_home">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" integrator="implicitfast"/>
  {VISUAL_BLOCK}
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.8 0.85 0.9" rgb2="0.5 0.55 0.6" width="64" height="64"/>
  </asset>
  <worldbody>
    {lights}
    <geom name="floor" type="plane" size="{(ex1 - ex0) / 2 + 8:.3g} {(ey1 - ey0) / 2 + 8:.3g} 0.1" pos="{cx:.3g} {cy:.3g} 0" rgba="0.35 0.4 0.35 1" {WORLD_CONTACT}/>
    {floors}
    {chr(10).join(walls)}
    {furniture}
    {chr(10).join(objects)}
    <body name="obstacle" mocap="true" pos="{OBSTACLE_PARK[0]} {OBSTACLE_PARK[1]} 0.3">
      <geom name="obstacle" type="box" size="0.3 0.3 0.3" rgba="0.75 0.55 0.3 1" {WORLD_CONTACT}/>
      <geom type="box" size="0.22 0.25 0.15" pos="0.02 0 0.45" rgba="0.7 0.5 0.28 1" {VISUAL_ONLY}/>
    </body>
    {base_xml(scene)}
    {camera("overview", (cx, cy - 0.01, 10.5), (cx, cy, 0.0), 42)}
    {camera("living_room_cam", (7.85, 0.15, 2.3), (4.6, 2.2, 0.2), 70)}
  </worldbody>
  <actuator>
    <velocity name="base_x" joint="base_x" kv="4000" forcerange="-400 400"/>
    <velocity name="base_y" joint="base_y" kv="4000" forcerange="-400 400"/>
    <velocity name="base_yaw" joint="base_yaw" kv="400" forcerange="-150 150"/>
  </actuator>
</mujoco>
"""
