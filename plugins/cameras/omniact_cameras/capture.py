"""The capture thread every real camera driver shares.

A background thread reads the source as fast as it delivers and keeps only the
latest frame, stamped with ``time.monotonic()`` when it was grabbed, so a slow
reader (the monitor at 10 Hz on a 30 fps camera) never gets a stale buffered
frame. :meth:`CaptureCamera.read` returns a frame it has not returned before,
waiting up to ``read_timeout_s`` for one.

While the source is down the thread reopens it with exponential backoff and
``read()`` raises :class:`~omniact_sdk.hal.DeviceNotConnectedError` (the
UNAVAILABLE result code); a source that keeps sending the same image for
``freeze_after_s`` is frozen and ``read()`` raises :class:`CameraFrozenError`,
a camera fault, so a stuck encoder is never mistaken for a scene that did not
change. Real sensors never repeat an image bit for bit: their noise differs.
"""

from __future__ import annotations

import hashlib
import logging
import threading
import time
from abc import abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Optional, Protocol

from pydantic import Field

from omniact_sdk.hal import Camera, CameraConfig, DeviceError, DeviceFaultError, DeviceNotConnectedError, Frame
from omniact_sdk.hal.device import DeviceTimeoutError

if TYPE_CHECKING:
    import numpy as np

__all__ = ["CameraFrozenError", "CameraModeError", "CaptureCamera", "CaptureConfig", "FrameSource", "LinkStatus"]

log = logging.getLogger("omniact.cameras")


class CameraModeError(DeviceError, ValueError):
    """The camera does not deliver the configured mode (resolution, pixel format)."""


class CameraFrozenError(DeviceFaultError, ConnectionError):
    """The camera keeps delivering the same image: the picture is not live (a
    fault of the camera, and, like a dropped link, no picture: skills that
    read it answer UNAVAILABLE)."""


class FrameSource(Protocol):
    """An opened camera or stream. ``grab`` blocks until the next image and
    returns it as HxWx3 uint8 RGB with its capture time (``time.monotonic()``)."""

    def grab(self) -> tuple["np.ndarray", float]: ...

    def close(self) -> None: ...


class CaptureConfig(CameraConfig):
    read_timeout_s: float = Field(default=2.0, gt=0, description="read() waits this long for a new frame")
    freeze_after_s: float = Field(default=3.0, ge=0, description="the same image for this long is a frozen "
                                                                  "camera (0: never)")
    reconnect_initial_s: float = Field(default=0.25, gt=0, description="first wait before reopening a lost source")
    reconnect_max_s: float = Field(default=10.0, gt=0, description="longest wait between reopening attempts")


@dataclass(frozen=True)
class LinkStatus:
    """What the capture thread knows now. ``state``: streaming, down, frozen or closed."""

    state: str
    since: float
    frames: int
    reconnects: int
    error: str = ""


class CaptureCamera(Camera):
    """A HAL camera fed by a capture thread. Drivers implement :meth:`_open`."""

    Config: ClassVar[type[CaptureConfig]] = CaptureConfig
    config: CaptureConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._cond = threading.Condition()
        self._latest: Optional[Frame] = None
        self._returned = 0  # seq of the last frame read() handed out
        self._seq = 0
        self._source: Optional[FrameSource] = None
        self._thread: Optional[threading.Thread] = None
        self._stop = threading.Event()
        self._down_since: Optional[float] = None
        self._error = ""
        self._reconnects = 0
        self._digest = b""
        self._same_since: Optional[float] = None
        self._same_count = 0

    # -- what a driver provides ----------------------------------------------
    @abstractmethod
    def _open(self) -> FrameSource:
        """Open the device or stream; raise DeviceNotConnectedError if it is not
        there and CameraModeError if it cannot give the configured mode."""

    def describe_source(self) -> str:
        """The device path or URL, for messages."""
        return self.name

    # -- lifecycle -------------------------------------------------------------
    def _on_configure(self) -> None:
        source = self._open()
        try:
            image, ts = source.grab()  # the first frame proves the mode before anyone relies on it
            self._check_mode(image)
        except Exception as exc:
            source.close()
            if isinstance(exc, DeviceError):
                raise
            raise DeviceNotConnectedError(f"{self.name}: {self.describe_source()} opened but gave no frame: "
                                          f"{type(exc).__name__}: {exc}") from exc
        self._stop.clear()
        self._source = source
        self._down_since = None
        self._error = ""
        self._publish(image, ts)
        self._thread = threading.Thread(target=self._run, name=f"omniact-camera-{self.name}", daemon=True)
        self._thread.start()

    def _on_cleanup(self) -> None:
        # The thread closes the source itself: releasing it under a running grab() can crash the library.
        self._stop.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout=self.config.read_timeout_s + 5.0)
        self._thread = None
        with self._cond:
            self._latest = None
            self._cond.notify_all()

    def _on_shutdown(self) -> None:
        self._stop.set()

    def _check_mode(self, image: "np.ndarray") -> None:
        h, w = self.config.height, self.config.width
        if image.ndim != 3 or image.shape[2] != 3:
            raise CameraModeError(f"{self.name}: {self.describe_source()} gives images of shape {image.shape}, "
                                  "not RGB")
        if image.shape[:2] != (h, w):
            raise CameraModeError(
                f"{self.name}: configured {w}x{h}, but {self.describe_source()} gives {image.shape[1]}x"
                f"{image.shape[0]}; set width = {image.shape[1]} and height = {image.shape[0]} in the device's "
                "config, or pick a mode the camera supports")

    # -- the capture thread ----------------------------------------------------
    def _publish(self, image: "np.ndarray", ts: float) -> None:
        digest = hashlib.blake2b(image.tobytes(), digest_size=16).digest()
        with self._cond:
            if digest == self._digest:
                self._same_count += 1
                if self._same_since is None:
                    self._same_since = ts
            else:
                self._digest, self._same_since, self._same_count = digest, None, 0
            self._seq += 1
            self._latest = Frame(image=image, timestamp=ts, camera=self.name, seq=self._seq)
            self._cond.notify_all()

    def _short(self, exc: BaseException) -> str:
        """An error's text without this camera's name in front (the caller adds it once)."""
        text = str(exc)
        prefix = f"{self.name}: "
        text = text[len(prefix):] if text.startswith(prefix) else text
        return text if isinstance(exc, DeviceError) else f"{type(exc).__name__}: {text}"

    def _mark_down(self, error: str) -> None:
        with self._cond:
            if self._down_since is None:
                self._down_since = time.monotonic()
                log.warning("%s: %s is down: %s", self.name, self.describe_source(), error)
            self._error = error
            self._latest = None  # a frame from before the drop is not what the camera sees now
            self._digest, self._same_since, self._same_count = b"", None, 0
            self._cond.notify_all()

    def _run(self) -> None:
        try:
            self._capture_loop()
        finally:
            source, self._source = self._source, None
            if source is not None:
                _close_quietly(source)

    def _capture_loop(self) -> None:
        delay = self.config.reconnect_initial_s
        while not self._stop.is_set():
            source = self._source
            if source is None:
                try:
                    source = self._open()
                    image, ts = source.grab()
                    self._check_mode(image)
                except Exception as exc:
                    if source is not None:
                        _close_quietly(source)
                    self._mark_down(f"reconnecting: {self._short(exc)}")
                    self._stop.wait(delay)
                    delay = min(delay * 2, self.config.reconnect_max_s)
                    continue
                self._source, delay = source, self.config.reconnect_initial_s
                if self._stop.is_set():
                    return
                with self._cond:
                    self._reconnects += 1
                    self._down_since, self._error = None, ""
                log.info("%s: %s is back", self.name, self.describe_source())
                self._publish(image, ts)
                continue
            try:
                image, ts = source.grab()
                if image.shape[:2] != (self.config.height, self.config.width):
                    raise CameraModeError(f"the stream changed to {image.shape[1]}x{image.shape[0]}")
            except Exception as exc:
                if self._stop.is_set():
                    return
                self._source = None
                _close_quietly(source)
                self._mark_down(self._short(exc))
                continue
            self._publish(image, ts)

    # -- reading ---------------------------------------------------------------
    def _do_read(self) -> Frame:
        deadline = time.monotonic() + self.config.read_timeout_s
        with self._cond:
            while True:
                self._raise_if_unusable()
                latest = self._latest
                if latest is not None and latest.seq > self._returned:
                    self._returned = latest.seq
                    return latest
                left = deadline - time.monotonic()
                if left <= 0:
                    raise DeviceTimeoutError(f"{self.name}: no new frame from {self.describe_source()} for "
                                             f"{self.config.read_timeout_s:g} s")
                self._cond.wait(left)

    def _raise_if_unusable(self) -> None:
        if self._down_since is not None:
            raise DeviceNotConnectedError(f"{self.name}: UNAVAILABLE: {self.describe_source()} is down ({self._error})")
        if self.frozen:
            raise CameraFrozenError(
                f"{self.name}: {self.describe_source()} is frozen: the same image for over "
                f"{self.config.freeze_after_s:g} s; the picture is not live (a stuck encoder or a camera that "
                "stopped capturing)")

    @property
    def frozen(self) -> bool:
        limit = self.config.freeze_after_s
        since = self._same_since
        return bool(limit) and since is not None and self._same_count >= 2 and time.monotonic() - since >= limit

    def status(self) -> LinkStatus:
        """The link's state now, for a health page or a test (answers in every lifecycle state)."""
        with self._cond:
            if self._thread is None:
                return LinkStatus("closed", time.monotonic(), self._seq, self._reconnects)
            if self._down_since is not None:
                return LinkStatus("down", self._down_since, self._seq, self._reconnects, self._error)
            if self.frozen:
                return LinkStatus("frozen", self._same_since or 0.0, self._seq, self._reconnects)
            since = self._latest.timestamp if self._latest is not None else time.monotonic()
            return LinkStatus("streaming", since, self._seq, self._reconnects)


def _close_quietly(source: FrameSource) -> None:
    try:
        source.close()
    except Exception:  # closing a dead link may fail; it is gone either way
        log.debug("closing a camera source failed", exc_info=True)
