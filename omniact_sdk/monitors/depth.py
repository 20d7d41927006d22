"""The depth tier: did something new come to rest inside the target place?

Object-agnostic (white, black, any colour) and indifferent to lighting and
camera noise: the before and after depth frames of each calibrated depth
camera (role ``depth``, see :mod:`.calibration`) are compared; pixels whose
surface came nearer are back-projected through the camera's geometry into the
world and kept if they fall inside the target place's volume. Their surface
area (each pixel covers ``(z/fx)(z/fy)`` square metres) is the evidence: a
placed object adds its visible top and sides. Pixels that went farther inside
the source volume say something left the source.

One camera is enough (container walls hide objects from some views; the 3-D
test keeps an object that landed *beside* the target out, whatever the
parallax). The verdict is None when no depth camera sees both frames.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Optional, Sequence

from pydantic import BaseModel, ConfigDict, Field

from .base import DEPTH_ENCODINGS, FrameSet, Monitor, NullSession, Verification, WatchSession, WatchTask
from .calibration import SceneCalibration
from .verdict import MovedObject, Verdict

if TYPE_CHECKING:
    import numpy as np

    from .calibration import CameraGeometry, PlaceVolume

__all__ = ["DepthEvidence", "DepthMonitor", "DepthSettings", "depth_evidence", "is_depth"]


def is_depth(frame: Any) -> bool:
    """A depth frame (float metres), not colour."""
    return getattr(frame, "encoding", "rgb8") in DEPTH_ENCODINGS


class DepthSettings(BaseModel):
    model_config = ConfigDict(extra="forbid")

    min_change_m: float = Field(default=0.012, gt=0, description="nearer by this much (plus 1% of the range) "
                                                                 "counts as a new surface")
    arrive_cm2: float = Field(default=6.0, gt=0, description="new surface inside the target that means 'arrived'")
    floor_m: float = Field(default=0.004, ge=0, description="points this close to the place's floor are floor")
    step: int = Field(default=2, ge=1, le=8, description="use every step-th pixel (speed)")


@dataclass
class DepthEvidence:
    arrived_cm2: float  # new surface inside the target volume, best camera
    left_cm2: float  # surface gone from inside the source volume, best camera
    cameras: dict[str, dict[str, float]]


def _points(geom: "CameraGeometry", depth: "np.ndarray", mask: "np.ndarray", step: int
            ) -> tuple["np.ndarray", "np.ndarray"]:
    """World points of the masked pixels (N x 3) and the surface area each covers (m^2)."""
    import numpy as np

    ys, xs = np.nonzero(mask)
    z = depth[ys, xs].astype(np.float64)
    sx, sy = geom.width / depth.shape[1], geom.height / depth.shape[0]  # depth may be a subsampled copy
    k = geom.camera_matrix
    fx, fy, cx, cy = k[0][0] / sx, k[1][1] / sy, k[0][2] / sx, k[1][2] / sy
    cam = np.stack([(xs + 0.5 - cx) * z / fx, (ys + 0.5 - cy) * z / fy, z], axis=1)
    pose = np.asarray(geom.camera_to_world, dtype=np.float64)
    world = cam @ pose[:3, :3].T + pose[:3, 3]
    return world, (z / fx) * (z / fy)


def _inside(points: "np.ndarray", vol: "PlaceVolume", floor: float) -> "np.ndarray":
    import numpy as np

    lo = np.asarray(vol.min) + (0.0, 0.0, floor)
    return np.all((points >= lo) & (points <= np.asarray(vol.max)), axis=1)


def depth_evidence(cal: SceneCalibration, task: WatchTask, before: FrameSet, after: FrameSet,
                   settings: Optional[DepthSettings] = None) -> Optional[DepthEvidence]:
    """New surface in the target volume and surface gone from the source volume; None if no depth view."""
    import numpy as np

    s = settings or DepthSettings()
    target = cal.places.get(cal.region_name(task.target))
    source = cal.places.get(cal.region_name(task.source)) if task.source else None
    if target is None:
        return None
    per: dict[str, dict[str, float]] = {}
    for cam in cal.depth_cameras():
        f0, f1 = before.get(cam), after.get(cam)
        if f0 is None or f1 is None or not (is_depth(f0) and is_depth(f1)):
            continue
        geom = cal.cameras[cam].geometry
        assert geom is not None  # the calibration enforces it for depth cameras
        d0 = np.asarray(f0.image, dtype=np.float32)[:: s.step, :: s.step]
        d1 = np.asarray(f1.image, dtype=np.float32)[:: s.step, :: s.step]
        ok = np.isfinite(d0) & np.isfinite(d1) & (d0 > 0.05) & (d1 > 0.05)
        tol = s.min_change_m + 0.01 * d0
        nearer = ok & (d1 < d0 - tol)
        farther = ok & (d1 > d0 + tol)
        pts, area = _points(geom, d1, nearer, 1)
        arrived = float(area[_inside(pts, target, s.floor_m)].sum()) * 1e4
        left = 0.0
        if source is not None:
            pts0, area0 = _points(geom, d0, farther, 1)
            left = float(area0[_inside(pts0, source, s.floor_m)].sum()) * 1e4
        per[cam] = {"arrived_cm2": round(arrived, 2), "left_cm2": round(left, 2)}
    if not per:
        return None
    return DepthEvidence(max(v["arrived_cm2"] for v in per.values()), max(v["left_cm2"] for v in per.values()), per)


class DepthMonitor(Monitor):
    """The depth tier alone (post-action checks; it does not watch)."""

    name = "depth"

    def __init__(self, calibration: Any = None, **options: Any) -> None:
        from .base import MonitorError

        if calibration is None:
            raise MonitorError("the depth monitor needs a scene calibration with depth cameras and places")
        self.calibration = (calibration if isinstance(calibration, SceneCalibration)
                            else SceneCalibration.load(calibration))
        self.settings = DepthSettings(**options)

    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        return NullSession()

    def judge(self, task: WatchTask, before: FrameSet, after: FrameSet
              ) -> tuple[Optional[bool], str, Optional[DepthEvidence]]:
        """(achieved or None, confidence, evidence)."""
        ev = depth_evidence(self.calibration, task, before, after, self.settings)
        if ev is None:
            return None, "low", None
        thr = self.settings.arrive_cm2
        ratio = ev.arrived_cm2 / thr
        confidence = "high" if ratio >= 2.0 or ratio <= 0.25 else "medium" if ratio >= 1.4 or ratio <= 0.5 else "low"
        return ev.arrived_cm2 >= thr, confidence, ev

    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        achieved, confidence, ev = self.judge(task, before, after)
        item, src, dst = task.item, task.source or "its place", task.target
        if ev is None:
            verdict = Verdict(observed_changes=["no depth camera sees the before and after frames"],
                              scene_change_notes=["depth tier: no evidence"], action_context_used=True,
                              state_update=f"The depth check cannot tell where the {item} is.", confidence="low")
            return Verification(self.name, verdict, None, time.perf_counter() - t0)
        changes = [f"{ev.arrived_cm2:.0f} cm2 of new surface inside the {dst}",
                   f"{ev.left_cm2:.0f} cm2 of surface gone from the {src}"]
        moved = [MovedObject(object=item, from_=src, to=dst if achieved else "unknown",
                             evidence="; ".join(f"{c}: {v['arrived_cm2']:.0f} cm2 new in the target"
                                                for c, v in ev.cameras.items()))] if achieved or ev.left_cm2 > 0 else []
        update = (f"The {item} is in the {dst}." if achieved else
                  f"Nothing new came to rest in the {dst}; the {item} did not arrive there.")
        verdict = Verdict(observed_changes=changes, objects_moved_or_removed=moved,
                          objects_remaining=[f"{item}: in the {dst}"] if achieved else [],
                          action_context_used=True, contradicts_requested_action=not achieved,
                          state_update=update, confidence=confidence)  # type: ignore[arg-type]
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0,
                            {"arrived_cm2": ev.arrived_cm2, "left_cm2": ev.left_cm2, "cameras": ev.cameras})
