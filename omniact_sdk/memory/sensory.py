"""Sensory memory: a bounded FIFO of recent frames per camera, outside the
planning context. Monitors and policies read frames by reference (no copies);
frames are immutable (:class:`omniact_sdk.hal.camera.Frame` is frozen) and a
producer must not write into an array after pushing it."""

from __future__ import annotations

import bisect
import threading
from collections import deque
from typing import TYPE_CHECKING, Optional

if TYPE_CHECKING:
    from ..hal.camera import Frame

__all__ = ["SensoryBuffer"]


class SensoryBuffer:
    """``maxlen`` frames per camera, optionally also bounded by age."""

    def __init__(self, maxlen: int = 64, max_age_s: Optional[float] = None) -> None:
        if maxlen < 1:
            raise ValueError("maxlen must be at least 1")
        self.maxlen = maxlen
        self.max_age_s = max_age_s
        self._frames: dict[str, deque["Frame"]] = {}
        self._lock = threading.Lock()

    def push(self, frame: "Frame") -> None:
        with self._lock:
            q = self._frames.get(frame.camera)
            if q is None:
                q = self._frames[frame.camera] = deque(maxlen=self.maxlen)
            if q and frame.timestamp < q[-1].timestamp:
                raise ValueError(
                    f"frame from {frame.camera!r} at {frame.timestamp} is older than the last one "
                    f"({q[-1].timestamp}); push frames in capture order"
                )
            q.append(frame)
            if self.max_age_s is not None:
                horizon = frame.timestamp - self.max_age_s
                while q and q[0].timestamp < horizon:
                    q.popleft()

    def latest(self, camera: str) -> Optional["Frame"]:
        with self._lock:
            q = self._frames.get(camera)
            return q[-1] if q else None

    def window(self, camera: str, since: float, until: Optional[float] = None) -> list["Frame"]:
        """Frames with ``since <= timestamp <= until``, oldest first (references)."""
        with self._lock:
            frames = list(self._frames.get(camera, ()))
        stamps = [f.timestamp for f in frames]
        lo = bisect.bisect_left(stamps, since)
        hi = len(frames) if until is None else bisect.bisect_right(stamps, until)
        return frames[lo:hi]

    def recent(self, camera: str, n: int) -> list["Frame"]:
        with self._lock:
            q = self._frames.get(camera, ())
            return list(q)[-n:] if n > 0 else []

    def cameras(self) -> list[str]:
        with self._lock:
            return sorted(self._frames)

    def __len__(self) -> int:
        with self._lock:
            return sum(len(q) for q in self._frames.values())

    def clear(self, camera: Optional[str] = None) -> None:
        with self._lock:
            if camera is None:
                self._frames.clear()
            else:
                self._frames.pop(camera, None)
