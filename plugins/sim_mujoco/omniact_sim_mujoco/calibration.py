"""Static monitor calibration of a tabletop world, computed from the scene and
the camera models the way an integrator would measure it once when mounting
cameras: container footprints projected through each fixed camera (pose and
field of view), the wrist camera's gripper region, and each object class's
nominal colour from the scene's catalogue. No live state is read: containers
and cameras do not move."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Optional, Sequence

if TYPE_CHECKING:
    from omniact_sdk.monitors.calibration import SceneCalibration

    from .world import SimWorld

__all__ = ["WRIST_GRIPPER_REGION", "project", "scene_calibration"]

#: Where a held object appears in the tabletop wrist camera (between the finger tips).
WRIST_GRIPPER_REGION = (0.3, 0.45, 0.7, 1.0)
_ABOVE = 0.09  # m above a container's walls still counted as "in" it (objects stand up)
_MARGIN = 0.01  # m around a container's footprint


def project(world: "SimWorld", camera: str, points: Sequence[Sequence[float]], width: int, height: int
            ) -> list[tuple[float, float]]:
    """Pixel coordinates of world points in a fixed camera (pinhole, MuJoCo's convention)."""
    import numpy as np

    m, d = world.model, world.data
    cid = m.camera(camera).id
    with world.lock:
        pos = d.cam_xpos[cid].copy()
        rot = d.cam_xmat[cid].reshape(3, 3).copy()
    f = (height / 2) / math.tan(math.radians(float(m.cam_fovy[cid])) / 2)
    out = []
    for p in points:
        c = rot.T @ (np.asarray(p, dtype=float) - pos)  # camera frame: x right, y up, looking along -z
        z = max(-c[2], 1e-6)
        out.append((width / 2 + f * c[0] / z, height / 2 - f * c[1] / z))
    return out


def _region(world: "SimWorld", camera: str, c: Any, width: int, height: int) -> Optional[tuple[float, ...]]:
    hx, hy = c.half_x + _MARGIN, c.half_y + _MARGIN
    top = c.floor + c.wall + _ABOVE
    pts = [(c.x + sx * hx, c.y + sy * hy, z) for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, top)]
    px = project(world, camera, pts, width, height)
    x0 = max(0.0, min(u for u, _ in px) / width)
    x1 = min(1.0, max(u for u, _ in px) / width)
    y0 = max(0.0, min(v for _, v in px) / height)
    y1 = min(1.0, max(v for _, v in px) / height)
    if x1 - x0 < 0.01 or y1 - y0 < 0.01:
        return None  # out of view
    return (round(x0, 4), round(y0, 4), round(x1, 4), round(y1, 4))


def scene_calibration(world: "SimWorld", fixed: Sequence[str] = ("front", "side"), wrist: Sequence[str] = ("wrist",),
                      width: int = 320, height: int = 240, names: Optional[dict[str, str]] = None
                      ) -> "SceneCalibration":
    """The calibration of a tabletop world's cameras. ``fixed`` and ``wrist`` are
    scene camera names; ``names`` maps them to device names (default: the same)."""
    from omniact_sdk.monitors.calibration import CameraCalibration, ObjectAppearance, SceneCalibration

    from .scene import KIND_ALIASES, OBJECT_KINDS

    names = names or {}

    cams: dict[str, CameraCalibration] = {}
    for cam in fixed:
        regions = {}
        for c in world.scene.containers:
            r = _region(world, cam, c, width, height)
            if r is not None:
                regions[c.name] = r
        cams[names.get(cam, cam)] = CameraCalibration(role="fixed", regions=regions)
    for cam in wrist:
        cams[names.get(cam, cam)] = CameraCalibration(role="wrist", regions={"gripper": WRIST_GRIPPER_REGION})
    objects: dict[str, ObjectAppearance] = {}
    for kind, spec in OBJECT_KINDS.items():
        names = {o.name for o in world.scene.objects if o.kind == kind and o.name != kind}
        names |= {alias for alias, k in KIND_ALIASES.items() if k == kind}
        rgb = tuple(int(round(255 * v)) for v in spec.rgba[:3])
        objects[kind] = ObjectAppearance(rgb=rgb, aliases=tuple(sorted(names)))  # type: ignore[arg-type]
    return SceneCalibration(cameras=cams, objects=objects)
