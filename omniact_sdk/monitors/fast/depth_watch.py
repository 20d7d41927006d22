"""The fast tier's object-agnostic watch for pick-and-place: what a wrist depth
camera sees between the fingers, and what the calibrated fixed depth cameras
see arrive in the target's 3-D volume. No colour model, so white, black and
any other object is watched alike, whatever the light.

Cues, per sample (depth read at about ``depth_width`` pixels across):

- *held object*: gripper-region pixels of the wrist depth nearer than
  ``grip_near_m`` and at least ``grip_gap_m`` nearer than the scene beyond
  (the 90th percentile of the wrist view), so the table under a grasp is not
  the object; held once they fill ``grip_held_frac`` of the region and sat
  still for two samples (what the arm sweeps past moves);
- *slipping / removed*: once the object is lifted (it stayed still while
  the scene beyond moved ``ride_m``, and the scene lies ``lift_m`` beyond
  it: what the open fingers hover over stays only while the arm does), the
  pixels that were the object one sample ago lie ``slip_m`` or more farther
  away (median): an object falling out of the grip
  moves away from the camera at once (a few mm in its first 30-50 ms), a
  removed one leaves the scene behind it in view; an object tilting in the
  grip moves a part toward the camera about as much (a tenth of its pixels
  nearer by ``still_m`` or ``tilt_share`` of the rest's move rules a slip out).
  Lifted, the fingers have closed: what closing them moves is not looked at;
- *gone*: the held object's pixels fell below ``lost_frac`` of their peak,
  once it rode along (what the open fingers hovered over leaves the view as
  the arm moves on; an object taken before the lift is left to verification);
- *put down*: new surface inside the target's volume (fixed depth cameras,
  before vs now, as the depth tier measures it) while the object is still
  held: from then on losing it from the gripper is expected. The place
  volumes end below the carry height, so an object carried over the target
  is not "in" it (a parallax-free test; no stillness wait, no deferral).
- *displaced*: until anything came between the fingers, surface gone from the source
  volume's lowest ``displaced_layer_m`` (where objects rest; the arm moves
  above it) and new surface there ``displaced_m`` or more away;
- *no progress*: no depth frame changed for ``stall_s``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional

from ..base import Anomaly, FrameSet, WatchTask
from .pixels import frame_time
from .watch import PickCues

if TYPE_CHECKING:
    import numpy as np

    from .monitor import FastMonitor

__all__ = ["DepthWatch", "depth_ready"]


def _is_depth(frame: Any) -> bool:
    from ..base import DEPTH_ENCODINGS

    return getattr(frame, "encoding", "rgb8") in DEPTH_ENCODINGS


def wrist_depth_cameras(mon: "FastMonitor", frames: FrameSet) -> list[str]:
    """Wrist cameras (with a gripper region) whose frame in ``frames`` is depth."""
    cal = mon.calibration
    return [c for c in cal.wrist_cameras() if _is_depth(frames.get(c)) and "gripper" in cal.cameras[c].regions]


def depth_ready(mon: "FastMonitor", before: FrameSet) -> bool:
    """The depth watch can run: a wrist depth frame and one calibrated fixed depth frame."""
    fixed = [c for c in mon.calibration.depth_cameras() if _is_depth(before.get(c))]
    return bool(fixed) and bool(wrist_depth_cameras(mon, before))


def _sub(frame: Any, width: int) -> "np.ndarray":
    import numpy as np

    img = np.asarray(frame.image, dtype=np.float32)
    step = max(1, int(round(img.shape[1] / width)))
    return img[::step, ::step] if step > 1 else img


@dataclass
class _Fixed:
    """One calibrated fixed depth camera: its before frame and what it has seen since."""

    before: "np.ndarray"
    last: Optional["np.ndarray"] = None


@dataclass
class DepthWatch(PickCues):
    mon: "FastMonitor"
    task: WatchTask
    before: FrameSet
    missing: str = ""  # why the object is known to be missing at the start ("" when it is not)
    fixed: dict[str, _Fixed] = field(default_factory=dict)
    wrist: str = ""
    prev_box: Optional["np.ndarray"] = None  # wrist gripper region at the previous sample
    prev_obj: Optional["np.ndarray"] = None  # its held-object pixels
    prev_t: Optional[float] = None
    peak: int = 0  # most held-object pixels seen
    reached: bool = False  # something came between the fingers: the displaced cue is over
    settled: int = 0  # samples in a row the object sat still between the fingers (before it first counted as held)
    lifted: bool = False
    placed: bool = False
    scene_last: Optional[float] = None  # the wrist view's scene depth at the previous sample
    rode: bool = False  # the object sat still between the fingers while the scene beyond moved
    last_wrist: Optional["np.ndarray"] = None
    wrist_moved: bool = False
    evidence: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        s = self.mon.settings
        for cam in self.mon.calibration.depth_cameras():
            f = self.before.get(cam)
            if _is_depth(f):
                self.fixed[cam] = _Fixed(_sub(f, s.depth_width))
        cams = wrist_depth_cameras(self.mon, self.before)
        self.wrist = cams[0] if cams else ""

    # -- the cues -------------------------------------------------------------
    def _grip(self, frames: FrameSet) -> Optional[tuple["np.ndarray", "np.ndarray", float]]:
        """(gripper-region depth, held-object mask, scene depth beyond) of the wrist depth frame."""
        import numpy as np

        f = frames.get(self.wrist)
        if not _is_depth(f):
            return None
        s = self.mon.settings
        d = _sub(f, s.depth_width)
        h, w = d.shape
        box = self.mon.calibration.cameras[self.wrist].pixels("gripper", w, h)
        if box is None:
            return None
        x0, y0, x1, y1 = box
        region = d[y0:y1, x0:x1]
        ok = np.isfinite(d) & (d > 0)
        scene = float(np.percentile(d[ok], 90)) if ok.any() else 0.0
        obj = np.isfinite(region) & (region > 0) & (region < min(s.grip_near_m, scene - s.grip_gap_m))
        if self.last_wrist is not None and self.last_wrist.shape == d.shape:
            self.wrist_moved = float((np.abs(d - self.last_wrist) > 0.01).mean()) > 0.002
        self.last_wrist = d
        return region, obj, scene

    def _places(self, frames: FrameSet) -> tuple[float, float, float, bool]:
        """(new surface in the target, surface gone from the source, largest displacement of new
        surface in the source from the gone surface (m); every cm2 and m from the best camera),
        and whether any fixed depth frame changed since the previous sample."""
        import numpy as np

        from ..depth import _inside, _points

        s, cal = self.mon.settings, self.mon.calibration
        target = cal.places.get(cal.region_name(self.task.target))
        source = cal.places.get(cal.region_name(self.task.source)) if self.task.source else None
        if source is not None:
            # Objects rest on the floor: only the source's lowest layer, above which the arm comes and goes.
            top = min(source.max[2], source.min[2] + s.displaced_layer_m)
            source = source.model_copy(update={"max": (source.max[0], source.max[1], top)})
        arrived = left = shift = 0.0
        moving = False
        for cam, fx in self.fixed.items():
            f = frames.get(cam)
            if not _is_depth(f):
                continue
            d1 = _sub(f, s.depth_width)
            d0 = fx.before
            if d1.shape != d0.shape:
                continue
            if fx.last is None or float((np.abs(d1 - fx.last) > 0.01).mean()) > 0.002:
                moving = True
            fx.last = d1
            geom = cal.cameras[cam].geometry
            assert geom is not None
            ok = np.isfinite(d0) & np.isfinite(d1) & (d0 > 0.05) & (d1 > 0.05)
            tol = s.depth_change_m + 0.01 * d0
            nearer = ok & (d1 < d0 - tol)
            if target is not None and nearer.any():
                pts, area = _points(geom, d1, nearer, 1)
                arrived = max(arrived, float(area[_inside(pts, target, 0.004)].sum()) * 1e4)
            if source is not None and not self.reached:
                farther = ok & (d1 > d0 + tol)
                if farther.any():
                    pts0, area0 = _points(geom, d0, farther, 1)
                    inside = _inside(pts0, source, 0.004)
                    gone = float(area0[inside].sum()) * 1e4
                    if gone > left:
                        left = gone
                        shift = 0.0
                        if nearer.any():
                            pts1, area1 = _points(geom, d1, nearer, 1)
                            new = _inside(pts1, source, 0.004)
                            if float(area1[new].sum()) * 1e4 >= s.displaced_cm2:
                                a = pts0[inside][:, :2].mean(axis=0)
                                b = pts1[new][:, :2].mean(axis=0)
                                shift = float(np.hypot(*(a - b)))
        return arrived, left, shift, moving

    # -- the check --------------------------------------------------------------
    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        import numpy as np

        s = self.mon.settings
        t = max((frame_time(f) for f in frames.values()), default=None)
        stamp = max((f.timestamp for f in frames.values()), default=None)
        if self.missing:
            return Anomaly("object_missing", self.missing, sim_time=t, timestamp=stamp)
        grip = self._grip(frames)
        arrived, left, shift, moving = self._places(frames)
        timely = self.prev_t is not None and t is not None and t - self.prev_t <= s.rate_window_s
        n_obj, away, toward, scene, depth = 0, 0.0, 0.0, 0.0, 0.0
        prev_scene = self.scene_last
        if grip is not None:
            region, obj, scene = grip
            self.scene_last = scene
            n_obj = int(obj.sum())
            depth = float(np.median(region[obj])) if n_obj else 0.0
            if self.prev_box is not None and self.prev_obj is not None and self.prev_box.shape == region.shape:
                if self.prev_obj.any():
                    # How far the object's pixels moved away from the camera (median: a pivot in the grip moves
                    # a rim both ways; a slip or a removal moves the whole object away). No reading: far.
                    diff = np.nan_to_num(region[self.prev_obj] - self.prev_box[self.prev_obj], nan=1.0)
                    away = float(np.median(diff))
                    toward = -float(np.percentile(diff, 10))
            self.prev_box, self.prev_obj = region, obj
            moving = moving or self.wrist_moved
        area = 1 if grip is None else max(grip[0].size, 1)
        held = n_obj >= s.grip_held_frac * area and (not self.peak or n_obj >= s.lost_frac * self.peak)
        # Held first when it sat still between the fingers for two samples: an object the arm sweeps past while
        # moving fills the region only for a moment, and moves.
        steady = held and timely and abs(away) < s.still_m and toward < s.still_m
        self.settled = self.settled + 1 if steady else 0 if not self.peak else self.settled
        held = held and (self.peak > 0 or self.settled >= 2)
        # Lifted once it also rode along while the scene beyond moved: one the open fingers hover over (a
        # pillbox in its tray before the grasp) stays put only while the arm does, with the tray floor far
        # beyond it; a held one keeps its depth as the scene recedes.
        if held and steady and prev_scene is not None and abs(scene - prev_scene) >= s.ride_m:
            self.rode = True
        if held:
            self.peak = max(self.peak, n_obj)
            self.lifted = self.lifted or (self.rode and scene - depth >= s.lift_m)
        in_target = arrived >= s.arrive_cm2
        # A tilt moves part of the object toward the camera about as much as the rest away (on the tuning
        # recordings a tenth moved at least 1.1x as far toward); a slip moves it mostly away (the fingers
        # closing behind a fallen object come nearer, a small share next to its fall).
        slipping = (self.lifted and timely and away >= s.slip_m
                    and toward <= max(s.still_m, away * s.tilt_share))
        # Gone only from a grip it rode in: an object the open fingers hovered over leaves the view as the arm
        # moves on, the same way a held one vanishes when taken.
        gone = self.peak > 0 and self.rode and n_obj < s.lost_frac * self.peak
        if held and in_target and not slipping:
            self.placed = True  # lowered into the target: letting go of it from now on is the plan
        self.prev_t = t
        evidence = {"grip_px": n_obj, "grip_peak": self.peak, "away_mm": round(away * 1000, 1),
                    "toward_mm": round(toward * 1000, 1), "scene_m": round(scene, 3), "grip_m": round(depth, 3), "arrived_cm2": round(arrived, 1), "left_cm2": round(left, 1),
                    "lifted": self.lifted, "put_down": self.placed}
        self.evidence = evidence  # the last sample's, for tuning traces
        item = self.task.item
        # Not excused by surface in the target now: an object falling over the target passes through its volume.
        lost = (slipping or gone) and not self.placed
        if self._agree("object_lost", lost):
            what = "is slipping out of the gripper" if slipping and not gone else "is no longer in the gripper"
            return Anomaly("object_lost", f"the {item} {what} and not in the {self.task.target}",
                           camera=self.wrist, sim_time=t, timestamp=stamp, evidence=evidence)
        # Only until the gripper reached the object (anything near between the fingers, once): lower down the
        # fingers themselves nudge it and come into the source's lowest layer, and a lifted object leaves it.
        self.reached = self.reached or n_obj >= 0.05 * area
        displaced = not self.reached and left >= s.displaced_cm2 and shift >= s.displaced_m
        if self._agree("object_displaced", displaced):
            return self._displaced(t, stamp, evidence)
        return self._stalled(moving, t, stamp, evidence)
