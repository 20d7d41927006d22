"""OpenCV ``VideoCapture`` as a :class:`~omniact_cameras.capture.FrameSource`:
the path of ``cameras.uvc`` (V4L2 devices, or a video file) and of
``cameras.stream`` with ``backend = "opencv"`` (its FFmpeg backend)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

if TYPE_CHECKING:
    import numpy as np

__all__ = ["VideoCaptureSource", "open_capture"]


def open_capture(target: Union[int, str], api: int, params: Sequence[int] = ()) -> Any:
    """``cv2.VideoCapture(target, api, params)``, or None when it did not open."""
    import cv2

    cap = cv2.VideoCapture(target, api, list(params)) if params else cv2.VideoCapture(target, api)
    if not cap.isOpened():
        cap.release()
        return None
    return cap


class VideoCaptureSource:
    """Frames from an opened ``cv2.VideoCapture``. A file has no clock of its
    own: with ``pace_fps`` it is played at that rate, and with ``loop`` it
    starts again at its end (a camera stand-in that never runs dry)."""

    def __init__(self, cap: Any, *, pace_fps: Optional[float] = None, loop: bool = False) -> None:
        self.cap = cap
        self.period = 1.0 / pace_fps if pace_fps else 0.0
        self.loop = loop
        self._next = time.monotonic()

    def grab(self) -> tuple["np.ndarray", float]:
        import cv2

        if self.period:
            delay = self._next - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            self._next = max(self._next + self.period, time.monotonic() - self.period)
        ok = self.cap.grab()
        if not ok and self.loop:
            self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok = self.cap.grab()
        if not ok:
            raise ConnectionError("no frame: the device stopped delivering or the stream ended")
        ts = time.monotonic()  # grab() returns when the frame was captured; decoding comes after
        ok, bgr = self.cap.retrieve()
        if not ok or bgr is None:
            raise ConnectionError("a frame was grabbed but could not be decoded")
        if bgr.ndim == 2:
            return cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB), ts
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), ts

    def close(self) -> None:
        self.cap.release()
