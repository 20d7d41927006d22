"""The fast tier's watchers, checked at the monitor rate while a call runs:
:class:`FastWatch` for pick-and-place (object missing, lost, displaced; no
progress), :class:`StallWatch` for everything else (no progress)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional

from ..base import Anomaly, FrameSet, WatchSession, WatchTask, colour_frames
from .pixels import (View, arrival, centroid, changed, dilate, dist, frame_time, grow, hue_pixels, is_shown,
                     new_pixels)

if TYPE_CHECKING:
    import numpy as np

    from ..appearance import Prepared
    from .monitor import FastMonitor

__all__ = ["FastWatch", "PickCues", "StallWatch"]


class StallWatch(WatchSession):
    """For calls that are not pick-and-place: only 'no progress'."""

    def __init__(self, mon: "FastMonitor", before: FrameSet) -> None:
        from ..appearance import prepare

        self.mon = mon
        self.last = {c: prepare(f.image) for c, f in colour_frames(before).items()}
        self.still_since: Optional[float] = None

    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        from ..appearance import prepare

        moved = False
        t = None
        for cam, f in colour_frames(frames).items():
            prep = prepare(f.image)
            prev = self.last.get(cam)
            self.last[cam] = prep
            t = frame_time(f)
            if prev is None or float(changed(prev, prep, self.mon.settings.diff_level).mean()) > 0.002:
                moved = True
        if t is None:
            return None
        if moved:
            self.still_since = None
            return None
        if self.still_since is None:
            self.still_since = t
        if t - self.still_since >= self.mon.settings.stall_s:
            return Anomaly("no_progress", f"nothing in view changed for {t - self.still_since:.1f} s", sim_time=t)
        return None


@dataclass(kw_only=True)
class PickCues(WatchSession):
    """What the two pick-and-place watches (hue, depth) share: the confirmation streak of each
    anomaly kind, the displaced verdict and the stall clock."""

    if TYPE_CHECKING:  # set by the subclass (annotations here would make fields)
        mon: "FastMonitor"
        task: WatchTask
    streak: dict[str, int] = field(default_factory=dict)
    still_since: Optional[float] = None

    def _agree(self, kind: str, now: bool) -> bool:
        n = self.streak.get(kind, 0) + 1 if now else 0
        self.streak[kind] = n
        return n >= self.mon.settings.confirm

    def _displaced(self, t: Optional[float], stamp: Optional[float], evidence: dict[str, Any]) -> Anomaly:
        return Anomaly("object_displaced", f"the {self.task.item} moved away from where it was seen in the "
                                           f"{self.task.source or 'scene'} before the gripper reached it",
                       sim_time=t, timestamp=stamp, evidence=evidence)

    def _stalled(self, moving: bool, t: Optional[float], stamp: Optional[float],
                 evidence: dict[str, Any]) -> Optional[Anomaly]:
        """'no progress' once nothing in view changed for ``stall_s``."""
        if t is None:
            return None
        if moving:
            self.still_since = None
            return None
        self.still_since = t if self.still_since is None else self.still_since
        if t - self.still_since >= self.mon.settings.stall_s:
            return Anomaly("no_progress", f"nothing in view changed for {t - self.still_since:.1f} s",
                           sim_time=t, timestamp=stamp, evidence=evidence)
        return None


@dataclass
class FastWatch(PickCues):
    mon: "FastMonitor"
    task: WatchTask
    views: list[View]
    why: str
    before: FrameSet
    held_peak: int = 0
    held: bool = False
    last: dict[str, "Prepared"] = field(default_factory=dict)
    grip_peak: int = 0  # the object's whole-wrist-view size (quarter scale) while held
    grip_prev: Optional[tuple[int, int]] = None  # (grip px, wrist px) at the previous sample, while lifted
    arrival_at: dict[str, list[tuple[float, float]]] = field(default_factory=dict)  # camera -> its last centroids
    # New object-like pixels already at the target when the object left its spot: what the arm uncovered or
    # a view through the lifted object, not the object put down; left out of the put-down test.
    arrival_base: Optional[dict[str, "np.ndarray"]] = None
    placed: bool = False  # put down at the target: losing it from the gripper is now expected
    hidden: int = 0  # samples in a row, once lifted and still held, with no fixed camera seeing it
    last_t: Optional[float] = None  # frame time of the previous sample
    doubt: str = ""  # lost from the gripper while looking put down ("still" / "hidden"): the next sample decides
    hue_sat: tuple[int, int] = (0, 0)  # the object's nominal hue and saturation (OpenCV units)

    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        from ..appearance import prepare

        s = self.mon.settings
        cal = self.mon.calibration
        t = max((frame_time(f) for f in frames.values()), default=None)
        stamp = max((f.timestamp for f in frames.values()), default=None)
        if not self.views:
            return Anomaly("object_missing", self.why, sim_time=t, timestamp=stamp)
        preps = {c: prepare(f.image) for c, f in colour_frames(frames).items()}
        # Held: the wrist camera sees the object between the fingers.
        wrist_px, wrist_area, wrist_cam, grip_px = 0, 0, "", 0
        for cam in cal.wrist_cameras():
            if cam in preps:
                h, w = preps[cam].shape
                box = cal.cameras[cam].pixels("gripper", w, h)
                if box is not None:
                    wrist_cam = cam
                    wrist_area = (box[2] - box[0]) * (box[3] - box[1])
                    wrist_px = self.views[0].model.count(preps[cam], box)
                    grip_px = hue_pixels(frames[cam].image, *self.hue_sat)
        if wrist_cam and wrist_px >= s.held_min_frac * wrist_area:
            self.held = True
        if self.held:
            self.held_peak = max(self.held_peak, wrist_px)
            self.grip_peak = max(self.grip_peak, grip_px)
        at_spot, in_source, at_target = 0.0, 0.0, 0.0
        moving, shown = False, False
        judged: list[bool] = []  # per fixed camera that sees the object: put down at the target?
        arrivals: dict[str, "np.ndarray"] = {}
        for v in self.views:
            prep = preps.get(v.camera)
            if prep is None:
                continue
            area = max(v.model.area, 1)
            at_spot = max(at_spot, v.model.count(prep, v.spot) / area)
            in_source = max(in_source, v.model.count(prep, v.source) / area)
            prev = self.last.get(v.camera)
            if prev is None or float(changed(prev, prep, s.diff_level).mean()) > 0.002:
                moving = True
            self.last[v.camera] = prep
            if v.target is None:
                continue
            new = new_pixels(v, prep, s.diff_level)  # once per camera: the checks below slice it
            at_target = max(at_target, float(arrival(v, new).sum()) / area)  # type: ignore[union-attr]
            if not self.held:
                continue
            arrivals[v.camera], still = self._resting_at_target(v, new)
            if is_shown(v, new):
                shown = True
                judged.append(still)
        # One camera is enough: containers hide objects from some views and a placed object can sit where
        # a camera cannot tell target from source. The price: an object held in the air can project onto
        # the target in one view (parallax) and, moving along that camera's line of sight, look still there.
        put_down = any(judged)
        lifted = self.held and at_spot < s.left_frac
        if lifted and self.arrival_base is None:
            self.arrival_base = {c: dilate(m) for c, m in arrivals.items()}
        # Both views of the size must shrink: the quarter-scale count is steady on large objects, the
        # full-resolution one on small ones (whose quarter-scale edge blocks mix with the background).
        slipping = (lifted and self.grip_prev is not None and grip_px < (1 - s.slip_drop) * self.grip_prev[0]
                    and wrist_px < (1 - s.slip_drop) * self.grip_prev[1])
        self.grip_prev = (grip_px, wrist_px) if lifted else None
        gone = (self.held and wrist_px < s.lost_frac * self.held_peak and grip_px < s.lost_frac * self.grip_peak)
        evidence = {"wrist_px": wrist_px, "held_peak": self.held_peak, "grip_px": grip_px,
                    "grip_peak": self.grip_peak, "at_spot": round(at_spot, 3), "in_source": round(in_source, 3),
                    "at_target": round(at_target, 3), "put_down": put_down, "hidden": self.hidden}
        item = self.task.item
        # Put down: still at the target in a fixed view, or lowered into a container whose walls hide
        # it (held, yet out of every fixed view for a while).
        why = "still" if put_down else "hidden" if self.hidden >= 2 else ""
        self.hidden = self.hidden + 1 if (lifted and not shown and wrist_px >= s.held_min_frac * wrist_area) else 0
        lost = False
        timely = self.last_t is not None and t is not None and t - self.last_t <= s.rate_window_s
        self.last_t = t
        if not timely:
            # Too sparse for rates and stillness: lost once gone from the gripper, unless some fixed camera
            # sees it at the target.
            lost = not self.placed and self.held and wrist_px < s.lost_frac * self.held_peak and \
                at_target < s.arrive_frac
            self.doubt = ""
        elif not self.placed:
            if self.doubt:
                # The last sample lost it from the gripper while it looked put down. The cameras are read
                # one after another while the arm moves, so one frame set can mix moments: believe the
                # put-down only if this sample agrees (still put down, or still out of every fixed view).
                self.placed = bool(why) if self.doubt == "still" else not shown
                lost = not self.placed and (gone or slipping)
                self.doubt = ""
            elif gone or slipping:
                self.doubt = why
                lost = not why
        if self._agree("object_lost", lost):
            what = ("is slipping out of the gripper" if timely and slipping and not gone
                    else "is no longer in the gripper")
            return Anomaly("object_lost", f"the {item} {what} and not in the {self.task.target}",
                           camera=wrist_cam, sim_time=t, timestamp=stamp, evidence=evidence)
        displaced = (not self.held and at_spot < s.left_frac and in_source >= s.left_frac
                     and self._moved_away(preps))
        if self._agree("object_displaced", displaced):
            return self._displaced(t, stamp, evidence)
        return self._stalled(moving, t, stamp, evidence)

    def _resting_at_target(self, v: View, new: "np.ndarray") -> tuple["np.ndarray", bool]:
        """Put down, as camera ``v`` sees it: object pixels newly at the target (a
        little around it too: an object on a container's rim), leaving out those
        there when it was lifted, that stayed put for two intervals in a row.
        Returns the new pixels near the target and the verdict."""
        s = self.mon.settings
        near = arrival(v, new, grow(v.target, 6, new.shape))  # type: ignore[arg-type]
        assert near is not None  # only called for views with a target
        base = (self.arrival_base or {}).get(v.camera)
        fresh = near.astype(bool) if base is None else near.astype(bool) & ~base
        centre = centroid(fresh) if float(fresh.sum()) / max(v.model.area, 1) >= s.arrive_frac / 2 else None
        track = self.arrival_at.pop(v.camera, [])
        track = (track + [centre])[-3:] if centre is not None else []
        if track:
            self.arrival_at[v.camera] = track
        return near, len(track) == 3 and all(dist(a, b) <= s.still_px for a, b in zip(track, track[1:]))

    def _moved_away(self, preps: Mapping[str, "Prepared"]) -> bool:
        """The object's blob is found elsewhere in the source, far from its spot."""
        import numpy as np

        import cv2

        for v in self.views:
            prep = preps.get(v.camera)
            if prep is None:
                continue
            x0, y0, x1, y1 = v.source
            mask = v.model.match(prep, v.source)
            n, _, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
            if n <= 1:
                continue
            best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            if stats[best, cv2.CC_STAT_AREA] < v.model.area * self.mon.settings.left_frac:
                continue
            cx, cy = cents[best][0] + x0, cents[best][1] + y0
            if ((cx - v.model.centroid[0]) ** 2 + (cy - v.model.centroid[1]) ** 2) ** 0.5 >= self.mon.settings.displaced_px:
                return True
        return False
