"""The fast pixel tier's monitor: learns the object's appearance from the
*before* frames, hands out a watcher per call and checks the result after it
(:mod:`.pixels`, :mod:`.watch`, :mod:`.verification`)."""

from __future__ import annotations

import time
from typing import Any, Literal, Mapping, Sequence, Union

from pydantic import BaseModel, ConfigDict, Field

from ..base import FrameSet, Monitor, MonitorError, Verification, WatchSession, WatchTask
from ..calibration import SceneCalibration
from .pixels import View, grow
from .verification import BLIND, judge, scene_change_verdict
from .watch import FastWatch, StallWatch

__all__ = ["FastMonitor", "FastMonitorSettings"]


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
    # The depth watch (used when a wrist depth frame and a calibrated fixed depth frame are there).
    watch: Literal["auto", "hue"] = Field(default="auto", description="pick-and-place watch: depth when the frames "
                                                                      "allow it, else hue (auto); or hue always")
    depth_width: int = Field(default=160, ge=16, description="depth frames are read at about this width")
    grip_near_m: float = Field(default=0.15, gt=0, description="wrist depth nearer than this in the gripper region "
                                                               "may be the held object")
    grip_gap_m: float = Field(default=0.03, ge=0, description="... and nearer than the scene beyond by this much")
    grip_held_frac: float = Field(default=0.3, gt=0, lt=1, description="share of the gripper region the object "
                                                                       "must fill to count as held")
    lift_m: float = Field(default=0.1, gt=0, description="scene this far beyond the held object: lifted")
    ride_m: float = Field(default=0.005, gt=0, description="the wrist view's scene moved this much between two "
                                                           "samples while the object between the fingers stayed: "
                                                           "it rides with the gripper (held)")
    slip_m: float = Field(default=0.005, gt=0, description="the held object's pixels moved this much farther from "
                                                           "the wrist camera (median) since the previous sample: "
                                                           "slipping or removed")
    still_m: float = Field(default=0.003, gt=0, description="a tenth of the object's pixels this much nearer (or "
                                                            "tilt_share of the others' move) is a tilt in the grip, "
                                                            "not a slip")
    tilt_share: float = Field(default=0.5, gt=0, le=1, description="a tilt moves a tenth of the object's pixels "
                                                                   "toward the camera about as far as the rest "
                                                                   "away (1:1); a slip moves them at most this "
                                                                   "share of that")
    depth_change_m: float = Field(default=0.012, gt=0, description="a fixed depth camera's new surface: nearer by "
                                                                   "this (plus 1% of the range)")
    arrive_cm2: float = Field(default=6.0, gt=0, description="new surface inside the target's volume that means "
                                                             "the object is in it (put down)")
    displaced_cm2: float = Field(default=5.0, gt=0, description="surface gone from the source (and new in it) "
                                                                "that can mean displaced")
    displaced_m: float = Field(default=0.03, gt=0, description="how far the new surface must lie from the gone one")
    displaced_layer_m: float = Field(default=0.05, gt=0, description="the source's lowest layer, where a pushed "
                                                                     "object is looked for")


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
    def _views(self, task: WatchTask, before: FrameSet) -> tuple[list[View], str]:
        """The object's model in each fixed camera that sees it at the source."""
        from ..appearance import ColourModel, prepare

        cal = self.calibration
        app = cal.appearance(task.item)
        if app is None:
            return [], f"no colour model for {task.item!r} in the calibration"
        if self.colour_blind(task):
            return [], BLIND
        views: list[View] = []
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
                    spot = grow(model.bbox, 3, prep.shape)
                    views.append(View(cam, model, box, target, spot, prep))
                    break
        return views, "" if views else f"the {task.item} is not visible at the {task.source or 'scene'}"

    def colour_blind(self, task: WatchTask) -> bool:
        """True for objects this tier cannot tell by colour (white, grey, black):
        it then only watches for stalls and leaves success to the skill's result."""
        from ..appearance import MIN_SAT, nominal_hsv

        app = self.calibration.appearance(task.item)
        return app is not None and nominal_hsv(app.rgb)[1] < MIN_SAT

    # -- watching --------------------------------------------------------------
    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        from .depth_watch import DepthWatch, depth_ready

        mode = self.settings.watch
        if task.is_manipulation and mode != "hue" and depth_ready(self, before):
            # Object-agnostic; the colour model, where the object has one, only says if it is missing.
            missing = ""
            seen = any(c in before for c in self.calibration.fixed_cameras())
            if seen and not self.colour_blind(task) and self.calibration.appearance(task.item) is not None:
                views, why = self._views(task, before)
                missing = "" if views else why
            return DepthWatch(self, task, before, missing=missing)
        if not task.is_manipulation or self.colour_blind(task):
            return StallWatch(self, before)
        from ..appearance import nominal_hsv

        views, why = self._views(task, before)
        app = self.calibration.appearance(task.item)
        hue, sat, _ = nominal_hsv(app.rgb) if app is not None else (0, 0, 0)
        return FastWatch(self, task, views, why, before, hue_sat=(hue, sat))

    # -- post-action check -------------------------------------------------------
    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        if not task.is_manipulation:
            verdict = scene_change_verdict(self, before, after)
            return Verification(self.name, verdict, None, time.perf_counter() - t0)
        views, why = self._views(task, before)
        verdict, achieved, details = judge(self, task, views, why, after)
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0, details)
