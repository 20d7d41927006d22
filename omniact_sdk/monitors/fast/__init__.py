"""The fast pixel tier (OpenCV): region-of-interest colour models and frame
differencing, a few milliseconds per check on one core.

What it decides from, per call: the object's appearance learned from the
*before* frame inside the source region of each fixed camera; the count of
object-like pixels in the source and target regions and, in a wrist camera,
in the gripper region; and the grey-level difference between frames.

While a pick-and-place runs, with a wrist depth camera and a calibrated fixed
depth camera in the frames: :class:`~.depth_watch.DepthWatch`, object-agnostic
(white, black, any colour; see that module). Without depth, the hue watch
(:class:`FastWatch`), as follows:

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

from .depth_watch import DepthWatch
from .monitor import FastMonitor, FastMonitorSettings
from .verification import BLIND
from .watch import FastWatch

__all__ = ["BLIND", "DepthWatch", "FastMonitor", "FastMonitorSettings", "FastWatch"]
