"""The HAL CameraContract against each driver, on real protocols over loopback:
a video file through cameras.uvc's VideoCapture path, HTTP MJPEG of the
MuJoCo scene through PyAV and through OpenCV's FFmpeg backend, and RTSP
(FFmpeg pushing H.264 to an RTSP server) through PyAV."""

from __future__ import annotations

from typing import Any, Callable

import pytest

from omniact_sdk.testing.hal_contract import CameraContract

from .conftest import H, W

pytestmark = pytest.mark.sim


class TestUvcFromVideoFile(CameraContract):
    @pytest.fixture
    def make_device(self, video_file: Any) -> Callable[[], Any]:
        from omniact_cameras.uvc import UvcCamera

        return lambda: UvcCamera({"device": str(video_file), "width": W, "height": H, "fps": 10}, name="front")


class TestStreamMjpegPyAV(CameraContract):
    @pytest.fixture
    def make_device(self, mjpeg: Any) -> Callable[[], Any]:
        from omniact_cameras.stream import StreamCamera

        return lambda: StreamCamera({"url": mjpeg.url, "width": W, "height": H, "backend": "pyav"}, name="front")


class TestStreamMjpegOpenCV(CameraContract):
    @pytest.fixture
    def make_device(self, mjpeg: Any) -> Callable[[], Any]:
        from omniact_cameras.stream import StreamCamera

        return lambda: StreamCamera({"url": mjpeg.url, "width": W, "height": H, "backend": "opencv"}, name="front")


class TestStreamRtspPyAV(CameraContract):
    @pytest.fixture
    def make_device(self, rtsp: Any) -> Callable[[], Any]:
        from omniact_cameras.stream import StreamCamera

        return lambda: StreamCamera({"url": rtsp.url, "width": W, "height": H, "backend": "pyav",
                                     "open_timeout_s": 10}, name="front")


def test_frames_show_the_scene_and_are_fresh(mjpeg: Any, world: Any) -> None:
    """What arrives is the rendered scene (JPEG-close), and a slow reader gets
    the latest frame, not the oldest buffered one."""
    import time

    import numpy as np

    from omniact_cameras.stream import StreamCamera

    with StreamCamera({"url": mjpeg.url, "width": W, "height": H}, name="front") as cam:
        first = cam.read()
        direct = world.render("front", W, H)
        assert np.abs(first.image.astype(int) - direct.astype(int)).mean() < 4.0
        time.sleep(1.0)  # about 15 frames go by
        late = cam.read()
        assert late.seq - first.seq >= 5  # it skipped to the newest
        assert time.monotonic() - late.timestamp < 0.5
        assert late.encoding == "rgb8" and late.camera == "front"
