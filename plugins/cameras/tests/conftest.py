"""Loopback camera sources for the driver tests: the MuJoCo tabletop rendered
offscreen, served as HTTP MJPEG by :class:`~omniact_cameras.mjpeg_server.MjpegServer`,
re-encoded to H.264 by FFmpeg and pushed to an RTSP server (Debian's
``rtsp-server-perl``), or written to a video file."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

W, H = 320, 240
RTSP_SERVER = shutil.which("rtsp-server-perl") or ("/usr/bin/rtsp-server-perl"
                                                   if os.path.exists("/usr/bin/rtsp-server-perl") else None)
FFMPEG = shutil.which("ffmpeg")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def world() -> Iterator[Any]:
    from omniact_sim_mujoco.world import SimWorld

    w = SimWorld.tabletop(0)
    yield w
    w.close()


@pytest.fixture
def make_mjpeg(world: Any) -> Iterator[Callable[..., Any]]:
    """``make_mjpeg(camera="front", fps=15, port=0, noise=0)``: a started server
    rendering the scene; ``noise`` adds a sensor's Gaussian noise (grey levels),
    so a still scene still gives frames that differ, as a real camera's do."""
    from omniact_cameras.mjpeg_server import MjpegServer

    made: list[Any] = []

    def make(camera: str = "front", fps: float = 15.0, port: int = 0, width: int = W, height: int = H,
             noise: float = 0.0) -> Any:
        import numpy as np

        rng = np.random.default_rng(0)

        def render() -> Any:
            image = world.render(camera, width, height)
            if noise:
                image = np.clip(image + rng.normal(0.0, noise, image.shape), 0, 255).astype(np.uint8)
            return image

        srv = MjpegServer(render, fps=fps, port=port).start()
        made.append(srv)
        return srv

    yield make
    for srv in made:
        srv.close()


@pytest.fixture
def mjpeg(make_mjpeg: Callable[..., Any]) -> Any:
    return make_mjpeg()


class RtspChain:
    """MJPEG server -> ffmpeg (H.264) -> RTSP server; ``url`` is what clients play."""

    def __init__(self, mjpeg_url: str) -> None:
        self.client_port, self.source_port, rtp = free_port(), free_port(), 20000 + (os.getpid() % 200) * 50
        self.url = f"rtsp://127.0.0.1:{self.client_port}/cam"
        self.server = subprocess.Popen(
            [RTSP_SERVER, "--clientport", str(self.client_port), "--serverport", str(self.source_port),
             "--client_listen_address", "127.0.0.1", "--source_listen_address", "127.0.0.1",
             "--rtp_start_port", str(rtp), "--loglevel", "2"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _wait_port(self.source_port)
        self.ffmpeg = subprocess.Popen(
            [FFMPEG, "-hide_banner", "-loglevel", "error", "-f", "mpjpeg", "-i", mjpeg_url, "-an", "-c:v", "libx264",
             "-preset", "ultrafast", "-tune", "zerolatency", "-g", "10", "-pix_fmt", "yuv420p", "-f", "rtsp",
             f"rtsp://127.0.0.1:{self.source_port}/cam"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(1.0)  # the publisher's ANNOUNCE/RECORD before the first client

    def close(self) -> None:
        for p in (self.ffmpeg, self.server):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


def _wait_port(port: int, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise RuntimeError(f"nothing listens on 127.0.0.1:{port} after {timeout:g} s")


@pytest.fixture(scope="class")
def rtsp() -> Iterator[RtspChain]:
    """One chain per test class (starting FFmpeg and the server takes a second or two)."""
    if RTSP_SERVER is None or FFMPEG is None:
        pytest.skip("needs Debian's ffmpeg and rtsp-server-perl (scripts/setup.sh installs them as root)")
    from omniact_cameras.mjpeg_server import MjpegServer
    from omniact_sim_mujoco.world import SimWorld

    w = SimWorld.tabletop(0)
    srv = MjpegServer(lambda: w.render("front", W, H), fps=15.0).start()
    chain = RtspChain(srv.url)
    yield chain
    chain.close()
    srv.close()
    w.close()


@pytest.fixture
def video_file(tmp_path: Path, world: Any) -> Path:
    """Two seconds of the scene's front camera at 10 fps (MJPG in AVI), with a
    sensor's noise so no two frames are alike, as with a real camera."""
    import cv2
    import numpy as np

    path = tmp_path / "front.avi"
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (W, H))
    assert out.isOpened()
    base = world.render("front", W, H).astype(np.int16)
    rng = np.random.default_rng(0)
    for _ in range(20):
        noisy = np.clip(base + rng.normal(0, 3, base.shape), 0, 255).astype(np.uint8)
        out.write(cv2.cvtColor(noisy, cv2.COLOR_RGB2BGR))
    out.release()
    return path


def sim_camera_model(world: Any, camera: str, width: int = W, height: int = H) -> Any:
    """What a calibration of a sim camera would give: MuJoCo's pinhole (fovy,
    centred) and its pose, turned to OpenCV's camera frame (y down, z forward);
    the sim's world frame stands for the robot base frame."""
    import math

    import numpy as np

    from omniact_cameras.calibration import CameraModel

    m, d = world.model, world.data
    cid = m.camera(camera).id
    f = (height / 2) / math.tan(math.radians(float(m.cam_fovy[cid])) / 2)
    rot = d.cam_xmat[cid].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
    ctb = np.eye(4)
    ctb[:3, :3], ctb[:3, 3] = rot, d.cam_xpos[cid]
    return CameraModel(width=width, height=height, camera_matrix=((f, 0, width / 2), (0, f, height / 2), (0, 0, 1)),
                       camera_to_base=ctb.tolist())
