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

__all__ = ["WRIST_GRIPPER_REGION", "camera_geometry", "place_volumes", "project", "scene_calibration"]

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


def camera_geometry(world: "SimWorld", camera: str, width: int, height: int) -> Any:
    """A fixed camera's pinhole model and pose (OpenCV axes), as a camera calibration gives them."""
    import numpy as np

    from omniact_sdk.monitors.calibration import CameraGeometry

    m, d = world.model, world.data
    cid = m.camera(camera).id
    with world.lock:
        pos = d.cam_xpos[cid].copy()
        rot = d.cam_xmat[cid].reshape(3, 3).copy()
    f = (height / 2) / math.tan(math.radians(float(m.cam_fovy[cid])) / 2)
    pose = np.eye(4)
    pose[:3, :3] = rot @ np.diag([1.0, -1.0, -1.0])  # MuJoCo looks along -z with y up; OpenCV along +z, y down
    pose[:3, 3] = pos
    k = ((f, 0.0, width / 2), (0.0, f, height / 2), (0.0, 0.0, 1.0))
    return CameraGeometry(width=width, height=height, camera_matrix=k,
                          camera_to_world=tuple(tuple(float(v) for v in row) for row in pose))  # type: ignore[arg-type]


def place_volumes(world: "SimWorld") -> dict[str, Any]:
    """Each container's footprint (plus a margin) from its floor to a little above its walls."""
    from omniact_sdk.monitors.calibration import PlaceVolume

    out = {}
    for c in world.scene.containers:
        hx, hy = c.half_x + _MARGIN, c.half_y + _MARGIN
        out[c.name] = PlaceVolume(min=(c.x - hx, c.y - hy, 0.0), max=(c.x + hx, c.y + hy, c.floor + c.wall + _ABOVE))
    return out


def scene_calibration(world: "SimWorld", fixed: Sequence[str] = ("front", "side"), wrist: Sequence[str] = ("wrist",),
                      width: int = 320, height: int = 240, names: Optional[dict[str, str]] = None,
                      depth: Sequence[str] = (), wrist_depth: Sequence[str] = ()) -> "SceneCalibration":
    """The calibration of a tabletop world's cameras. ``fixed`` and ``wrist`` are
    scene camera names; ``names`` maps them to device names (default: the same).
    ``depth`` lists fixed scene cameras whose depth stream is a device of its own,
    named ``<camera>_depth`` (or as ``names`` says); ``wrist_depth`` the same for
    wrist cameras (role ``wrist`` with the gripper region: a moving camera has no
    fixed pose, and the watch only needs where the fingers hold an object)."""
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
    for cam in depth:
        key = f"{cam}_depth"
        cams[names.get(key, key)] = CameraCalibration(role="depth", geometry=camera_geometry(world, cam, width, height))
    for cam in wrist_depth:
        key = f"{cam}_depth"
        cams[names.get(key, key)] = CameraCalibration(role="wrist", regions={"gripper": WRIST_GRIPPER_REGION})
    objects: dict[str, ObjectAppearance] = {}
    for kind, spec in OBJECT_KINDS.items():
        aliases = {o.name for o in world.scene.objects if o.kind == kind and o.name != kind}
        aliases |= {alias for alias, k in KIND_ALIASES.items() if k == kind}
        rgb = tuple(int(round(255 * v)) for v in spec.rgba[:3])
        objects[kind] = ObjectAppearance(rgb=rgb, aliases=tuple(sorted(aliases)))  # type: ignore[arg-type]
    return SceneCalibration(cameras=cams, objects=objects, places=place_volumes(world))
