"""``cameras.uvc``: a V4L2 / UVC webcam through OpenCV's ``VideoCapture``.

``device`` is an index (``0``), a device path (``/dev/video0``, or a stable
``/dev/v4l/by-id/...`` link) or a video file, which is opened by the same
``VideoCapture`` code path and played at ``fps`` (a camera stand-in for tests
and replays). The requested mode (``width`` x ``height`` at ``fps``, pixel
format ``fourcc``) is checked against the first frame at configure time.
"""

from __future__ import annotations

import glob
import os
import sys
from typing import Literal, Optional, Union

from pydantic import Field, field_validator

from omniact_sdk.hal import DeviceNotConnectedError

from .capture import CaptureCamera, CaptureConfig, FrameSource
from .videocapture import VideoCaptureSource, open_capture

__all__ = ["UvcCamera", "UvcCameraConfig"]


class UvcCameraConfig(CaptureConfig):
    device: Union[int, str] = Field(default=0, description="index, /dev/videoN path or a video file")
    width: int = Field(default=640, ge=16, le=4096)
    height: int = Field(default=480, ge=16, le=4096)
    fps: float = Field(default=30.0, gt=0, le=240)
    fourcc: Optional[str] = Field(default=None, description="pixel format to ask for, e.g. MJPG or YUYV")
    backend: Literal["auto", "v4l2", "any"] = Field(default="auto", description="auto: V4L2 for devices on Linux")
    loop: bool = Field(default=True, description="a video file starts again at its end")

    @field_validator("fourcc")
    @classmethod
    def _four(cls, value: Optional[str]) -> Optional[str]:
        if value is not None and len(value) != 4:
            raise ValueError(f"fourcc is four characters (MJPG, YUYV, H264), got {value!r}")
        return value


class UvcCamera(CaptureCamera):
    """A webcam (or a video file standing in for one)."""

    Config = UvcCameraConfig
    config: UvcCameraConfig

    def describe_source(self) -> str:
        d = self.config.device
        return f"camera {d}" if isinstance(d, int) else str(d)

    def _is_file(self) -> bool:
        d = self.config.device
        return isinstance(d, str) and not d.startswith("/dev/") and os.path.isfile(d)

    def _open(self) -> FrameSource:
        import cv2

        cfg = self.config
        is_file = self._is_file()
        target: Union[int, str] = cfg.device
        if isinstance(target, str) and target.isdigit():
            target = int(target)
        if isinstance(target, str) and not is_file and not os.path.exists(target):
            raise DeviceNotConnectedError(f"{self.name}: no video device or file {target!r}; "
                                          f"devices here: {_devices()}")
        v4l2 = cfg.backend == "v4l2" or (cfg.backend == "auto" and not is_file and sys.platform.startswith("linux"))
        cap = open_capture(target, cv2.CAP_V4L2 if v4l2 else cv2.CAP_ANY)
        if cap is None:
            raise DeviceNotConnectedError(f"{self.name}: cannot open {self.describe_source()} (unplugged, busy in "
                                          f"another program, or no permission); devices here: {_devices()}")
        if not is_file:
            # Pixel format first: the sizes a UVC camera offers depend on it.
            if cfg.fourcc:
                cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*cfg.fourcc))
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, cfg.width)
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, cfg.height)
            cap.set(cv2.CAP_PROP_FPS, cfg.fps)
            cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # the driver's queue: the capture thread drains it anyway
        return VideoCaptureSource(cap, pace_fps=cfg.fps if is_file else None, loop=is_file and cfg.loop)


def _devices() -> str:
    found = sorted(glob.glob("/dev/video*"))
    return ", ".join(found) if found else "none"
