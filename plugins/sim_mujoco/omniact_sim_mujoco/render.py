"""Offscreen rendering on one dedicated thread.

An EGL context can be current on one thread at a time, and monitors read
frames from threads other than the one stepping physics, so every GL call of
a world happens on its render thread. The scene is copied from the simulator
state under the world lock (``mjv_updateScene``); drawing happens outside it.
"""

from __future__ import annotations

import os
import queue
import struct
import threading
import zlib
from concurrent.futures import Future
from typing import TYPE_CHECKING, Any, Callable, Optional

if TYPE_CHECKING:
    import mujoco
    import numpy as np


def ensure_gl_backend() -> None:
    """Pick EGL (headless, works on the CPU with Mesa) unless the user chose one."""
    os.environ.setdefault("MUJOCO_GL", "egl")


class RenderThread:
    """Owns the renderers of one model; ``render`` is callable from any thread."""

    def __init__(self, model: "mujoco.MjModel", data: "mujoco.MjData", lock: threading.RLock) -> None:
        self._model, self._data, self._lock = model, data, lock
        self._jobs: "queue.Queue[Optional[tuple[Callable[[], Any], Future]]]" = queue.Queue()
        self._renderers: dict[tuple[int, int], Any] = {}
        self._thread: Optional[threading.Thread] = None
        self._start_lock = threading.Lock()

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                break
            fn, fut = job
            if fut.set_running_or_notify_cancel():
                try:
                    fut.set_result(fn())
                except BaseException as exc:  # noqa: BLE001 - handed to the caller
                    fut.set_exception(exc)
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def _submit(self, fn: Callable[[], Any]) -> Any:
        with self._start_lock:
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="sim-render", daemon=True)
                self._thread.start()
        fut: Future = Future()
        self._jobs.put((fn, fut))
        return fut.result()

    def _renderer(self, width: int, height: int) -> Any:
        import mujoco

        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = mujoco.Renderer(self._model, height=height, width=width)
        return self._renderers[key]

    def render(self, camera: str, width: int, height: int, *, segmentation: bool = False,
               depth: bool = False) -> "np.ndarray":
        """RGB (HxWx3 uint8), with ``segmentation`` the (HxWx2) object id/type map, with ``depth``
        the distance along the optical axis in metres (HxW float32, what a depth camera reports)."""

        def job() -> "np.ndarray":
            r = self._renderer(width, height)
            r.disable_segmentation_rendering()
            r.disable_depth_rendering()
            if segmentation:
                r.enable_segmentation_rendering()
            elif depth:
                r.enable_depth_rendering()
            with self._lock:
                r.update_scene(self._data, camera=camera)
            return r.render().copy()

        if threading.current_thread() is self._thread:
            return job()
        return self._submit(job)

    def close(self) -> None:
        with self._start_lock:
            if self._thread is not None and self._thread.is_alive():
                self._jobs.put(None)
                self._thread.join(timeout=5.0)
            self._thread = None


def write_png(path: str, image: "np.ndarray") -> None:
    """An RGB uint8 image as PNG with the standard library only."""
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[y].tobytes() for y in range(h))

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)
