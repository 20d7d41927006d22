"""The fast tier's post-action check: from the before and after frames, did
the object leave its source and arrive at the target (manipulation), or did the
scene change at all (everything else)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

from ..base import FrameSet, WatchTask, colour_frames
from ..verdict import MovedObject, Verdict
from .pixels import View, arrived_fraction, brightness_gain, changed

if TYPE_CHECKING:
    from .monitor import FastMonitor

__all__ = ["BLIND", "gripper_state", "judge", "scene_change_verdict"]

#: Why a view is missing for an achromatic object (not a failure: the tier is blind to it).
BLIND = "no distinctive colour: the pixel tier cannot track this object"


def judge(mon: "FastMonitor", task: WatchTask, views: list[View], why: str, after: FrameSet
          ) -> tuple[Verdict, Optional[bool], dict[str, Any]]:
    """Achieved when the object left its source spot and new object-like pixels appeared at the target."""
    from ..appearance import prepare

    s = mon.settings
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
        arrived = arrived_fraction(view, prep, s.diff_level)
        gain = brightness_gain(view.before, prep)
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
                      gripper_or_arm_state=gripper_state(mon, views, after), scene_change_notes=notes,
                      action_context_used=True, contradicts_requested_action=not achieved,
                      state_update=update, confidence=confidence)  # type: ignore[arg-type]
    return verdict, achieved, {"cameras": per_cam}


def gripper_state(mon: "FastMonitor", views: list[View], frames: FrameSet) -> str:
    from ..appearance import prepare

    if not views:
        return "unknown"
    for cam in mon.calibration.wrist_cameras():
        f = colour_frames(frames).get(cam)  # a wrist depth stream has no colours to count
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


def scene_change_verdict(mon: "FastMonitor", before: FrameSet, after: FrameSet) -> Verdict:
    from ..appearance import prepare

    changes = []
    for cam, f0 in colour_frames(before).items():
        f1 = after.get(cam)
        if f1 is None:
            continue
        frac = float(changed(prepare(f0.image), prepare(f1.image), mon.settings.diff_level).mean())
        changes.append(f"{cam}: {frac:.0%} of the view changed")
    return Verdict(observed_changes=changes or ["no frames to compare"], action_context_used=False,
                   state_update="; ".join(changes) or "no visual evidence", confidence="low")
