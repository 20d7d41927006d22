"""The fast pixel tier (OpenCV): region-of-interest colour models and frame
differencing, a few milliseconds per check on one core.

What it decides from, per call: the object's appearance learned from the
*before* frame inside the source region of each fixed camera; the count of
object-like pixels in the source and target regions and, in a wrist camera,
in the gripper region; and the grey-level difference between frames.

While a pick-and-place runs (:class:`FastWatch`):

- ``object_missing``: the object is not visible at the source when the call starts;
- ``object_lost``: the wrist camera saw the object in the gripper and it is
  gone from the gripper now, or, once lifted, it shrank abruptly in the wrist
  view between two samples (falling away from the camera: a slip is caught in
  its first centimetres, not after it has landed). Neither counts once the
  object has been put down: new object pixels at the target that stay still
  in a fixed camera (a falling object passing in front of the target moves; a
  placed one does not), or held out of every fixed view (inside a container);
  a loss that looks like a put-down waits one sample for confirmation;
- ``object_displaced``: before it was held, the object left the spot where it
  was learned but is still in the source region (pushed aside);
- ``no_progress``: no fixed camera changed for ``stall_s`` seconds.

After the call (:meth:`FastMonitor.verify`): achieved when the object left its
source spot and new object-like pixels appeared in the target region.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence, Union

from pydantic import BaseModel, ConfigDict, Field

from .base import Anomaly, FrameSet, Monitor, MonitorError, Verification, WatchSession, WatchTask
from .calibration import SceneCalibration
from .verdict import MovedObject, Verdict

if TYPE_CHECKING:
    import numpy as np

    from ..hal.camera import Frame
    from .appearance import ColourModel, Prepared

__all__ = ["FastMonitor", "FastMonitorSettings"]

Box = tuple[int, int, int, int]


#: Why a view is missing for an achromatic object (not a failure: the tier is blind to it).
BLIND = "no distinctive colour: the pixel tier cannot track this object"

class FastMonitorSettings(BaseModel):
    """Thresholds of the pixel tier (fractions are of the object's learned area)."""

    model_config = ConfigDict(extra="forbid")

    held_min_frac: float = Field(default=0.03, gt=0, lt=1, description="gripper region fraction that means 'held'")
    lost_frac: float = Field(default=0.45, gt=0, lt=1, description="of the peak held count: below it, gone")
    arrive_frac: float = Field(default=0.12, gt=0, description="new object pixels at the target for 'arrived'")
    left_frac: float = Field(default=0.5, gt=0, lt=1, description="object pixels left at its spot for 'still there'")
    displaced_px: float = Field(default=6.0, ge=1, description="pixels the object must move to count as displaced")
    diff_level: int = Field(default=22, ge=1, le=255, description="grey-level change that counts as changed")
    stall_s: float = Field(default=4.0, gt=0, description="seconds without any change before 'no progress'")
    confirm: int = Field(default=1, ge=1, le=10, description="consecutive samples that must agree on an anomaly")
    slip_drop: float = Field(default=0.15, gt=0, lt=1, description="share of the lifted object's wrist-view "
                                                                 "pixels lost from one sample to the next that "
                                                                 "means 'slipping'")
    still_px: float = Field(default=4.5, gt=0, description="pixels the new object pixels at the target may move "
                                                           "between samples and still count as put down")
    rate_window_s: float = Field(default=0.25, gt=0, description="longest frame-time interval between samples for "
                                                                 "the slip and stillness cues (a simulator running "
                                                                 "faster than real time samples sparser)")


def _frame_time(f: "Frame") -> float:
    return f.sim_time if f.sim_time is not None else f.timestamp


@dataclass
class _View:
    """One fixed camera's view of the object at the start of a call."""

    camera: str
    model: "ColourModel"
    source: Box
    target: Optional[Box]
    spot: Box  # the object's learned bounding box, grown a little
    before: "Prepared"


def _grow(box: Box, px: int, shape: tuple[int, int]) -> Box:
    h, w = shape
    return (max(0, box[0] - px), max(0, box[1] - px), min(w, box[2] + px), min(h, box[3] + px))


class FastMonitor(Monitor):
    """The OpenCV tier. ``calibration`` is a :class:`SceneCalibration`, a dict
    or a JSON path; the other keyword options are :class:`FastMonitorSettings`."""

    name = "fast"

    def __init__(self, calibration: Union[SceneCalibration, Mapping[str, Any], str, None] = None, **options: Any) -> None:
        if calibration is None:
            raise MonitorError("the fast monitor needs a scene calibration (regions per camera, object colours); "
                               "pass calibration=PATH or a dict, see docs/executor.md")
        self.calibration = (calibration if isinstance(calibration, SceneCalibration)
                            else SceneCalibration.load(calibration))  # type: ignore[arg-type]
        self.settings = FastMonitorSettings(**options)

    # -- learning ------------------------------------------------------------
    def _views(self, task: WatchTask, before: FrameSet) -> tuple[list[_View], str]:
        """The object's model in each fixed camera that sees it at the source."""
        from .appearance import ColourModel, prepare

        cal = self.calibration
        app = cal.appearance(task.item)
        if app is None:
            return [], f"no colour model for {task.item!r} in the calibration"
        if self.colour_blind(task):
            return [], BLIND
        views: list[_View] = []
        for cam in cal.fixed_cameras():
            frame = before.get(cam)
            if frame is None:
                continue
            prep = prepare(frame.image)
            h, w = prep.shape
            cc = cal.cameras[cam]
            sources = [cal.region_name(task.source)] if task.source else list(cc.regions)
            target = cc.pixels(cal.region_name(task.target), w, h)
            for src in sources:
                box = cc.pixels(src, w, h)
                if box is None or (target is not None and src == cal.region_name(task.target)):
                    continue
                model = ColourModel.learn(prep, box, app.rgb)
                if model is not None:
                    spot = _grow(model.bbox, 3, prep.shape)
                    views.append(_View(cam, model, box, target, spot, prep))
                    break
        return views, "" if views else f"the {task.item} is not visible at the {task.source or 'scene'}"

    def colour_blind(self, task: WatchTask) -> bool:
        """True for objects this tier cannot tell by colour (white, grey, black):
        it then only watches for stalls and leaves success to the skill's result."""
        from .appearance import MIN_SAT, nominal_hsv

        app = self.calibration.appearance(task.item)
        return app is not None and nominal_hsv(app.rgb)[1] < MIN_SAT

    # -- watching --------------------------------------------------------------
    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        if not task.is_manipulation or self.colour_blind(task):
            return _StallWatch(self, before)
        from .appearance import nominal_hsv

        views, why = self._views(task, before)
        app = self.calibration.appearance(task.item)
        hue, sat, _ = nominal_hsv(app.rgb) if app is not None else (0, 0, 0)
        return FastWatch(self, task, views, why, before, hue_sat=(hue, sat))

    # -- post-action check -------------------------------------------------------
    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        if not task.is_manipulation:
            verdict = _scene_change_verdict(self, before, after)
            return Verification(self.name, verdict, None, time.perf_counter() - t0)
        views, why = self._views(task, before)
        verdict, achieved, details = self._judge(task, views, why, after)
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0, details)

    def _judge(self, task: WatchTask, views: list[_View], why: str, after: FrameSet
               ) -> tuple[Verdict, Optional[bool], dict[str, Any]]:
        from .appearance import prepare

        s = self.settings
        item, src, dst = task.item, task.source or "its place", task.target
        if why == BLIND:
            v = Verdict(observed_changes=[f"the {item} cannot be told from its surroundings by colour"],
                        gripper_or_arm_state="unknown", scene_change_notes=[why], action_context_used=True,
                        state_update=f"The pixel monitor cannot verify the {item} (no distinctive colour).",
                        confidence="low")
            return v, None, {"reason": why}
        if not views:
            v = Verdict(observed_changes=[f"the {item} is not visible at the {src} in the before frames"],
                        objects_remaining=[], gripper_or_arm_state="unknown",
                        scene_change_notes=[why], action_context_used=True, contradicts_requested_action=True,
                        state_update=f"The {item} was not seen at the {src} before the action; "
                                     f"it is not in the {dst}.", confidence="medium")
            return v, False, {"reason": why}
        per_cam: dict[str, dict[str, Any]] = {}
        best_arrived, best_left = 0.0, 1.0
        notes: list[str] = []
        for view in views:
            frame = after.get(view.camera)
            if frame is None:
                continue
            prep = prepare(frame.image)
            left_here = view.model.count(prep, view.spot) / max(view.model.area, 1)
            arrived = _arrived(view, prep, s.diff_level)
            gain = _gain(view.before, prep)
            if abs(gain - 1.0) > 0.15:
                notes.append(f"{view.camera}: overall brightness changed by {100 * (1 / gain - 1):+.0f}%")
            per_cam[view.camera] = {"left_at_source": round(left_here, 3), "arrived_at_target": round(arrived, 3),
                                    "learned_px": view.model.area}
            best_arrived = max(best_arrived, arrived)
            best_left = min(best_left, left_here)
        gone = best_left < s.left_frac
        arrived = best_arrived >= s.arrive_frac
        achieved = gone and arrived
        margin = min(abs(best_arrived - s.arrive_frac) / s.arrive_frac, abs(best_left - s.left_frac) / s.left_frac)
        confidence = "high" if margin > 0.5 else "medium" if margin > 0.2 else "low"
        changes, moved, remaining = [], [], []
        if gone:
            changes.append(f"the {item} is no longer at its spot in the {src}")
        else:
            changes.append(f"the {item} is still visible at its spot in the {src}")
            remaining.append(f"{item}: in the {src}")
        if arrived:
            changes.append(f"{item}-coloured pixels newly appear in the {dst}")
            remaining.append(f"{item}: in the {dst}")
        elif dst:
            changes.append(f"no {item}-coloured change in the {dst}")
        if gone:
            moved.append(MovedObject(object=item, from_=src, to=dst if arrived else "unknown",
                                     evidence="; ".join(f"{c}: {d['left_at_source']:.0%} left at the source, "
                                                        f"{d['arrived_at_target']:.0%} new at the target"
                                                        for c, d in per_cam.items())))
        if achieved:
            update = f"The {item} moved from the {src} into the {dst}."
        elif gone:
            update = f"The {item} left the {src} but is not visible in the {dst}; its location is unknown."
        else:
            update = f"The {item} is still in the {src}; the {dst} shows no {item}."
        verdict = Verdict(observed_changes=changes, objects_moved_or_removed=moved, objects_remaining=remaining,
                          gripper_or_arm_state=_gripper_state(self, views, after), scene_change_notes=notes,
                          action_context_used=True, contradicts_requested_action=not achieved,
                          state_update=update, confidence=confidence)  # type: ignore[arg-type]
        return verdict, achieved, {"cameras": per_cam}


def _new_pixels(view: _View, prep: "Prepared", level: int) -> "np.ndarray":
    """Object-like pixels that changed since the *before* frame (0/1, whole frame)."""
    return view.model.match(prep) & _changed(view.before, prep, level)


def _arrival(view: _View, new: "np.ndarray", box: Optional[Box] = None) -> Optional["np.ndarray"]:
    """The new object-like pixels in the target region (or ``box``; 0/1, in its
    coordinates), leaving out where it overlaps the source region."""
    if view.target is None:
        return None
    x0, y0, x1, y1 = box or view.target
    out = new[y0:y1, x0:x1].copy()
    sx0, sy0, sx1, sy1 = view.source
    ox0, oy0, ox1, oy1 = max(x0, sx0), max(y0, sy0), min(x1, sx1), min(y1, sy1)
    if ox0 < ox1 and oy0 < oy1:  # from this camera the two places overlap: that part proves nothing
        out[oy0 - y0:oy1 - y0, ox0 - x0:ox1 - x0] = 0
    return out


def _arrived(view: _View, prep: "Prepared", level: int) -> float:
    """New object-like pixels in the target region, as a fraction of the object's learned area."""
    new = _arrival(view, _new_pixels(view, prep, level))
    return 0.0 if new is None else float(new.sum()) / max(view.model.area, 1)


def _shown(view: _View, new: "np.ndarray") -> bool:
    """The object is in this fixed view somewhere off its old spot: new
    object-like pixels worth a fifth of its area."""
    x0, y0, x1, y1 = view.spot
    return int(new.sum()) - int(new[y0:y1, x0:x1].sum()) >= 0.2 * view.model.area


def _dilate(mask: "np.ndarray", px: int = 2) -> "np.ndarray":
    import cv2

    return cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_RECT, (2 * px + 1, 2 * px + 1))).astype(bool)


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return float(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5)


def _centroid(mask: "np.ndarray") -> Optional[tuple[float, float]]:
    import numpy as np

    ys, xs = np.nonzero(mask)
    return (float(xs.mean()), float(ys.mean())) if len(xs) else None


def _hue_pixels(image: "np.ndarray", hue: int, sat: int) -> int:
    """Pixels of the object's nominal colour in a quarter-size copy of the whole
    image: averaging 4x4 blocks removes most sensor noise and shading speckle,
    so the count follows the object's apparent size, not its texture."""
    import cv2

    from .appearance import hue_mask

    h, w = image.shape[:2]
    small = cv2.resize(image, (max(1, w // 4), max(1, h // 4)), interpolation=cv2.INTER_AREA)
    return int(hue_mask(cv2.cvtColor(small, cv2.COLOR_RGB2HSV), hue, sat).sum())


def _changed(a: "Prepared", b: "Prepared", level: int) -> "np.ndarray":
    """Where two frames differ, after matching their overall brightness."""
    import numpy as np

    import cv2

    gain = _gain(a, b)
    scaled = np.clip(b.gray.astype(np.float32) * gain, 0, 255).astype(np.uint8) if abs(gain - 1) > 0.02 else b.gray
    diff = cv2.absdiff(a.gray, scaled)
    return (diff >= level).astype(np.uint8)


def _gain(a: "Prepared", b: "Prepared") -> float:
    import numpy as np

    mb = float(np.median(b.gray))
    return float(np.median(a.gray)) / mb if mb > 1 else 1.0


def _gripper_state(mon: FastMonitor, views: list[_View], frames: FrameSet) -> str:
    from .appearance import prepare

    if not views:
        return "unknown"
    for cam in mon.calibration.wrist_cameras():
        f = frames.get(cam)
        if f is None:
            continue
        prep = prepare(f.image)
        h, w = prep.shape
        box = mon.calibration.cameras[cam].pixels("gripper", w, h)
        if box is None:
            continue
        frac = views[0].model.count(prep, box) / max((box[2] - box[0]) * (box[3] - box[1]), 1)
        held = frac >= mon.settings.held_min_frac
        return f"{cam} camera: the gripper {'holds something the colour of the object' if held else 'looks empty'}"
    return "unknown"


def _scene_change_verdict(mon: FastMonitor, before: FrameSet, after: FrameSet) -> Verdict:
    from .appearance import prepare

    changes = []
    for cam, f0 in before.items():
        f1 = after.get(cam)
        if f1 is None:
            continue
        frac = float(_changed(prepare(f0.image), prepare(f1.image), mon.settings.diff_level).mean())
        changes.append(f"{cam}: {frac:.0%} of the view changed")
    return Verdict(observed_changes=changes or ["no frames to compare"], action_context_used=False,
                   state_update="; ".join(changes) or "no visual evidence", confidence="low")


class _StallWatch(WatchSession):
    """For calls that are not pick-and-place: only 'no progress'."""

    def __init__(self, mon: FastMonitor, before: FrameSet) -> None:
        from .appearance import prepare

        self.mon = mon
        self.last = {c: prepare(f.image) for c, f in before.items()}
        self.still_since: Optional[float] = None

    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        from .appearance import prepare

        moved = False
        t = None
        for cam, f in frames.items():
            prep = prepare(f.image)
            prev = self.last.get(cam)
            self.last[cam] = prep
            t = _frame_time(f)
            if prev is None or float(_changed(prev, prep, self.mon.settings.diff_level).mean()) > 0.002:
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


@dataclass
class FastWatch(WatchSession):
    mon: FastMonitor
    task: WatchTask
    views: list[_View]
    why: str
    before: FrameSet
    held_peak: int = 0
    held: bool = False
    streak: dict[str, int] = field(default_factory=dict)
    still_since: Optional[float] = None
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

    def _agree(self, kind: str, now: bool) -> bool:
        n = self.streak.get(kind, 0) + 1 if now else 0
        self.streak[kind] = n
        return n >= self.mon.settings.confirm

    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        from .appearance import prepare

        s = self.mon.settings
        cal = self.mon.calibration
        t = max((_frame_time(f) for f in frames.values()), default=None)
        stamp = max((f.timestamp for f in frames.values()), default=None)
        if not self.views:
            return Anomaly("object_missing", self.why, sim_time=t, timestamp=stamp)
        preps = {c: prepare(f.image) for c, f in frames.items()}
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
                    grip_px = _hue_pixels(frames[cam].image, *self.hue_sat)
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
            if prev is None or float(_changed(prev, prep, s.diff_level).mean()) > 0.002:
                moving = True
            self.last[v.camera] = prep
            if v.target is None:
                continue
            new = _new_pixels(v, prep, s.diff_level)  # once per camera: the checks below slice it
            at_target = max(at_target, float(_arrival(v, new).sum()) / area)  # type: ignore[union-attr]
            if not self.held:
                continue
            arrivals[v.camera], still = self._resting_at_target(v, new)
            if _shown(v, new):
                shown = True
                judged.append(still)
        # One camera is enough: containers hide objects from some views and a placed object can sit where
        # a camera cannot tell target from source. The price: an object held in the air can project onto
        # the target in one view (parallax) and, moving along that camera's line of sight, look still there.
        put_down = any(judged)
        lifted = self.held and at_spot < s.left_frac
        if lifted and self.arrival_base is None:
            self.arrival_base = {c: _dilate(m) for c, m in arrivals.items()}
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
            return Anomaly("object_displaced", f"the {item} moved away from where it was seen in the "
                                               f"{self.task.source or 'scene'} before the gripper reached it",
                           sim_time=t, timestamp=stamp, evidence=evidence)
        if t is not None:
            if moving:
                self.still_since = None
            else:
                self.still_since = t if self.still_since is None else self.still_since
                if t - self.still_since >= s.stall_s:
                    return Anomaly("no_progress", f"nothing in view changed for {t - self.still_since:.1f} s",
                                   sim_time=t, timestamp=stamp, evidence=evidence)
        return None

    def _resting_at_target(self, v: _View, new: "np.ndarray") -> tuple["np.ndarray", bool]:
        """Put down, as camera ``v`` sees it: object pixels newly at the target (a
        little around it too: an object on a container's rim), leaving out those
        there when it was lifted, that stayed put for two intervals in a row.
        Returns the new pixels near the target and the verdict."""
        s = self.mon.settings
        near = _arrival(v, new, _grow(v.target, 6, new.shape))  # type: ignore[arg-type]
        assert near is not None  # only called for views with a target
        base = (self.arrival_base or {}).get(v.camera)
        fresh = near.astype(bool) if base is None else near.astype(bool) & ~base
        centre = _centroid(fresh) if float(fresh.sum()) / max(v.model.area, 1) >= s.arrive_frac / 2 else None
        track = self.arrival_at.pop(v.camera, [])
        track = (track + [centre])[-3:] if centre is not None else []
        if track:
            self.arrival_at[v.camera] = track
        return near, len(track) == 3 and all(_dist(a, b) <= s.still_px for a, b in zip(track, track[1:]))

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

