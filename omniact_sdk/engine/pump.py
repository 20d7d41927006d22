"""The frame pump: reads the HAL cameras at the monitor rate and pushes the
frames into sensory memory, so monitors judge freshly rendered pixels.

One pump serves every physical call of an executor; it runs while at least one
call needs it (:meth:`FramePump.acquire` / :meth:`release`). Watchers wait on
:meth:`wait_newer` for the next set of frames instead of polling.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import TYPE_CHECKING, Mapping, Optional

if TYPE_CHECKING:
    from ..hal.camera import Camera, Frame
    from ..memory.sensory import SensoryBuffer

__all__ = ["FramePump"]

log = logging.getLogger("omniact.engine.pump")


class FramePump:
    def __init__(self, cameras: Mapping[str, "Camera"], buffer: "SensoryBuffer", rate_hz: float = 10.0) -> None:
        if rate_hz <= 0:
            raise ValueError("rate_hz must be positive")
        self.cameras = dict(cameras)
        self.buffer = buffer
        self.period = 1.0 / rate_hz
        self._cond = threading.Condition()
        self._generation = 0
        self._latest: dict[str, "Frame"] = {}
        self._users = 0
        self._thread: Optional[threading.Thread] = None
        self._stop = threading.Event()
        self.errors: list[str] = []  # the most recent read failures, for feedback
        self.last_ok: Optional[float] = None

    # -- one capture ---------------------------------------------------------
    def capture(self) -> dict[str, "Frame"]:
        """Read every camera once now; push and return the frames (failed reads are skipped)."""
        frames: dict[str, "Frame"] = {}
        for name, cam in self.cameras.items():
            try:
                frame = cam.read()
            except Exception as exc:  # a camera dropping out must not kill the pump
                self.errors = (self.errors + [f"{name}: {type(exc).__name__}: {exc}"])[-5:]
                with self._cond:
                    self._latest.pop(name, None)  # its last frame is not what it sees now
                continue
            frames[name] = frame
            try:
                self.buffer.push(frame)
            except ValueError as exc:  # out-of-order timestamps from a driver
                self.errors = (self.errors + [f"{name}: {exc}"])[-5:]
        if frames:
            with self._cond:
                self._latest.update(frames)
                self._generation += 1
                self.last_ok = time.monotonic()
                self._cond.notify_all()
        return frames

    def latest(self) -> tuple[int, dict[str, "Frame"]]:
        with self._cond:
            return self._generation, dict(self._latest)

    def wait_newer(self, generation: int, timeout: float) -> tuple[int, dict[str, "Frame"]]:
        """The frames of the first capture after ``generation`` (or the current ones on timeout)."""
        with self._cond:
            self._cond.wait_for(lambda: self._generation > generation, timeout)
            return self._generation, dict(self._latest)

    # -- background sampling ---------------------------------------------------
    def acquire(self) -> None:
        with self._cond:
            self._users += 1
            if self._thread is None or not self._thread.is_alive():
                self._stop.clear()
                self._thread = threading.Thread(target=self._run, name="omniact-frame-pump", daemon=True)
                self._thread.start()

    def release(self) -> None:
        with self._cond:
            self._users = max(0, self._users - 1)
            if self._users == 0:
                self._stop.set()

    def _run(self) -> None:
        next_at = time.monotonic()
        while not self._stop.is_set():
            self.capture()
            next_at += self.period
            delay = next_at - time.monotonic()
            if delay < 0:  # reading took longer than a period: do not try to catch up
                next_at = time.monotonic()
                delay = 0.0
            self._stop.wait(delay)

    def close(self) -> None:
        self._stop.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout=2.0)
