"""``cameras.stream``: an IP camera's RTSP or HTTP MJPEG stream.

Decoded by PyAV (FFmpeg's libraries, the ``stream`` extra) or by OpenCV's
FFmpeg backend (``backend = "opencv"``, or ``auto`` without PyAV). The
capture thread (:mod:`.capture`) reconnects with exponential backoff when the
stream drops, and ``read()`` answers UNAVAILABLE
(:class:`~omniact_sdk.hal.DeviceNotConnectedError`) until it is back.
Timestamps are the time each frame was decoded on this machine: the camera's
own clock is not synchronised with it.
"""

from __future__ import annotations

import importlib.util
import time
from typing import TYPE_CHECKING, Literal, Optional
from urllib.parse import urlsplit, urlunsplit

from pydantic import Field, field_validator

from omniact_sdk.errors import require
from omniact_sdk.hal import DeviceNotConnectedError

from .capture import CaptureCamera, CaptureConfig, FrameSource
from .videocapture import VideoCaptureSource, open_capture

if TYPE_CHECKING:
    import numpy as np

__all__ = ["PyAVSource", "StreamCamera", "StreamCameraConfig"]

_SCHEMES = ("rtsp", "rtsps", "http", "https")


class StreamCameraConfig(CaptureConfig):
    url: str = Field(min_length=1, description="rtsp://, rtsps://, http:// or https:// (MJPEG) address")
    backend: Literal["auto", "pyav", "opencv"] = Field(default="auto", description="auto: PyAV if installed")
    rtsp_transport: Optional[Literal["tcp", "udp"]] = Field(default=None, description="RTSP transport "
                                                                                        "(default: FFmpeg's choice)")
    open_timeout_s: float = Field(default=5.0, gt=0, description="connecting and reading the stream's header")
    stall_timeout_s: float = Field(default=3.0, gt=0, description="no data for this long drops the connection")
    probe_s: float = Field(default=0.5, gt=0, le=10, description="how long FFmpeg analyses the stream when "
                                                                  "opening it (PyAV)")

    @field_validator("url")
    @classmethod
    def _scheme(cls, url: str) -> str:
        scheme = urlsplit(url).scheme.lower()
        if scheme not in _SCHEMES:
            raise ValueError(f"url must start with {', '.join(s + '://' for s in _SCHEMES)}; got {url!r}")
        return url


class PyAVSource:
    """Decoded frames of the first video stream of an FFmpeg input."""

    def __init__(self, url: str, *, options: dict[str, str], open_timeout: float, read_timeout: float) -> None:
        av = require("av", distribution="omniact-cameras", extra="stream")
        self.container = av.open(url, mode="r", options=options, timeout=(open_timeout, read_timeout))
        try:
            self.stream = self.container.streams.video[0]
        except IndexError:
            self.container.close()
            raise ConnectionError(f"{_redact(url)} has no video stream") from None
        self._frames = self.container.decode(self.stream)

    def grab(self) -> tuple["np.ndarray", float]:
        try:
            frame = next(self._frames)
        except StopIteration:
            raise ConnectionError("the stream ended") from None
        ts = time.monotonic()
        return frame.to_ndarray(format="rgb24"), ts

    def close(self) -> None:
        self.container.close()


class StreamCamera(CaptureCamera):
    """A network camera stream."""

    Config = StreamCameraConfig
    config: StreamCameraConfig

    def describe_source(self) -> str:
        return _redact(self.config.url)

    def uses_pyav(self) -> bool:
        b = self.config.backend
        return b == "pyav" or (b == "auto" and importlib.util.find_spec("av") is not None)

    def _open(self) -> FrameSource:
        cfg = self.config
        try:
            if self.uses_pyav():
                return PyAVSource(cfg.url, options=self._ffmpeg_options(), open_timeout=cfg.open_timeout_s,
                                  read_timeout=cfg.stall_timeout_s)
            return self._open_opencv()
        except (DeviceNotConnectedError, ImportError):  # already clear; ImportError names the extra
            raise
        except Exception as exc:
            why = getattr(exc, "strerror", None) or str(exc)  # PyAV's errors repeat the URL
            raise DeviceNotConnectedError(f"{self.name}: cannot open {self.describe_source()}: "
                                          f"{type(exc).__name__}: {why}") from exc

    def _ffmpeg_options(self) -> dict[str, str]:
        # Live view, not playback: no input buffering, frames out as soon as they are decoded.
        opts = {"fflags": "nobuffer", "flags": "low_delay", "analyzeduration": str(int(self.config.probe_s * 1e6)),
                "probesize": "1000000"}  # FFmpeg's defaults probe for seconds: slow to open a live camera
        if urlsplit(self.config.url).scheme.lower().startswith("rtsp"):
            if self.config.rtsp_transport:
                opts["rtsp_transport"] = self.config.rtsp_transport
            opts["timeout"] = str(int(self.config.stall_timeout_s * 1e6))  # socket I/O, microseconds
        return opts

    def _open_opencv(self) -> FrameSource:
        import os

        import cv2

        cfg = self.config
        if cfg.rtsp_transport:
            # OpenCV reads FFmpeg's options from this variable only (process-wide).
            os.environ["OPENCV_FFMPEG_CAPTURE_OPTIONS"] = f"rtsp_transport;{cfg.rtsp_transport}"
        cap = open_capture(cfg.url, cv2.CAP_FFMPEG, [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, int(cfg.open_timeout_s * 1000),
                                                      cv2.CAP_PROP_READ_TIMEOUT_MSEC, int(cfg.stall_timeout_s * 1000)])
        if cap is None:
            raise DeviceNotConnectedError(f"{self.name}: OpenCV's FFmpeg backend cannot open {self.describe_source()}")
        return VideoCaptureSource(cap)


def _redact(url: str) -> str:
    """The URL without its password (IP camera URLs often carry one)."""
    parts = urlsplit(url)
    if parts.password is None:
        return url
    host = parts.hostname or ""
    netloc = f"{parts.username}:***@{host}" + (f":{parts.port}" if parts.port else "")
    return urlunsplit((parts.scheme, netloc, parts.path, parts.query, parts.fragment))
