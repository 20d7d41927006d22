"""``cameras.realsense``: an Intel RealSense's colour stream (and depth, aligned
to colour, where the model has it) through ``pyrealsense2`` (the ``realsense``
extra). Its factory intrinsics are the calibration (:meth:`camera_model`): a
deployment adds only ``camera_to_base``."""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING, Any, Optional

from pydantic import Field

from omniact_sdk.errors import require
from omniact_sdk.hal import DeviceNotConnectedError, Frame

from .calibration import CameraModel
from .capture import CameraModeError, CaptureCamera, CaptureConfig, FrameSource

if TYPE_CHECKING:
    import numpy as np

__all__ = ["RealSenseCamera", "RealSenseConfig"]


class RealSenseConfig(CaptureConfig):
    serial: Optional[str] = Field(default=None, description="which camera (default: the only one)")
    width: int = Field(default=640, ge=16, le=4096)
    height: int = Field(default=480, ge=16, le=4096)
    fps: float = Field(default=30.0, gt=0, le=90)
    depth: bool = Field(default=False, description="also stream depth, aligned to the colour image")


class _RealSenseSource:
    def __init__(self, rs: Any, pipeline: Any, depth_scale: Optional[float], timeout_ms: int) -> None:
        self.rs, self.pipeline, self.timeout_ms = rs, pipeline, timeout_ms
        self.align = rs.align(rs.stream.color) if depth_scale is not None else None
        self.depth_scale = depth_scale
        self.lock = threading.Lock()
        self.depth: Optional[tuple[float, "np.ndarray"]] = None  # (capture time, metres)

    def grab(self) -> tuple["np.ndarray", float]:
        import numpy as np

        frames = self.pipeline.wait_for_frames(self.timeout_ms)
        ts = time.monotonic()
        if self.align is not None:
            frames = self.align.process(frames)
            d = frames.get_depth_frame()
            if d:
                metres = np.asanyarray(d.get_data()).astype(np.float32) * float(self.depth_scale or 0.001)
                with self.lock:
                    self.depth = (ts, metres)
        colour = frames.get_color_frame()
        if not colour:
            raise ConnectionError("the RealSense sent a frame set without colour")
        return np.asanyarray(colour.get_data()).copy(), ts

    def close(self) -> None:
        self.pipeline.stop()


class RealSenseCamera(CaptureCamera):
    """An Intel RealSense D400-series (or any librealsense camera with colour)."""

    Config = RealSenseConfig
    config: RealSenseConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._factory: Optional[CameraModel] = None
        self._rs_source: Optional[_RealSenseSource] = None

    def describe_source(self) -> str:
        return f"RealSense {self.config.serial}" if self.config.serial else "the RealSense"

    def _open(self) -> FrameSource:
        rs = require("pyrealsense2", distribution="omniact-cameras", extra="realsense")
        cfg = self.config
        ctx = rs.context()
        serials = [d.get_info(rs.camera_info.serial_number) for d in ctx.query_devices()]
        if not serials:
            raise DeviceNotConnectedError(f"{self.name}: no RealSense camera found (plugged into USB 3? "
                                          "udev rules installed?)")
        if cfg.serial and cfg.serial not in serials:
            raise DeviceNotConnectedError(f"{self.name}: no RealSense with serial {cfg.serial}; found: "
                                          f"{', '.join(serials)}")
        if not cfg.serial and len(serials) > 1:
            raise DeviceNotConnectedError(f"{self.name}: {len(serials)} RealSense cameras; set serial to one of "
                                          f"{', '.join(serials)}")
        pipeline = rs.pipeline(ctx)
        rc = rs.config()
        rc.enable_device(cfg.serial or serials[0])
        rc.enable_stream(rs.stream.color, cfg.width, cfg.height, rs.format.rgb8, int(cfg.fps))
        if cfg.depth:
            rc.enable_stream(rs.stream.depth, cfg.width, cfg.height, rs.format.z16, int(cfg.fps))
        if not rc.can_resolve(rs.pipeline_wrapper(pipeline)):
            raise CameraModeError(f"{self.name}: {self.describe_source()} has no {cfg.width}x{cfg.height} at "
                                  f"{cfg.fps:g} fps colour{' and depth' if cfg.depth else ''} mode "
                                  "(rs-enumerate-devices lists its modes)")
        profile = pipeline.start(rc)
        k = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
        coeffs = tuple(float(c) for c in k.coeffs)
        self._factory = CameraModel(width=k.width, height=k.height,
                                    camera_matrix=((k.fx, 0.0, k.ppx), (0.0, k.fy, k.ppy), (0.0, 0.0, 1.0)),
                                    distortion=coeffs if any(coeffs) else ())
        scale = profile.get_device().first_depth_sensor().get_depth_scale() if cfg.depth else None
        self._rs_source = _RealSenseSource(rs, pipeline, scale, int(self.config.read_timeout_s * 1000))
        return self._rs_source

    def camera_model(self) -> Optional[CameraModel]:
        """The factory intrinsics of the colour stream (after configure())."""
        return self._factory

    def read_depth(self) -> Optional[Frame]:
        """The latest depth image (float32 metres, aligned to colour), or None."""
        src = self._rs_source
        if src is None or src.depth is None:
            return None
        with src.lock:
            ts, metres = src.depth  # type: ignore[misc]
        return Frame(image=metres, timestamp=ts, camera=self.name, encoding="32FC1")
