"""An HTTP MJPEG server (``multipart/x-mixed-replace``, as IP cameras serve
it) for any source of RGB images: re-stream a HAL camera, or stand in for an
IP camera on loopback in tests and benchmarks.

With ``source`` it captures and sends frames at ``fps``; without one, each
:meth:`MjpegServer.publish` sends one frame. :meth:`freeze` makes it resend
its last JPEG unchanged (a stuck encoder); :meth:`close` drops every client
(the camera died).
"""

from __future__ import annotations

import logging
import socket
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import TYPE_CHECKING, Callable, Optional

if TYPE_CHECKING:
    import numpy as np

__all__ = ["MjpegServer"]

log = logging.getLogger("omniact.cameras.mjpeg")
BOUNDARY = "omniactframe"


class MjpegServer:
    def __init__(self, source: Optional[Callable[[], "np.ndarray"]] = None, *, fps: float = 10.0,
                 quality: int = 90, host: str = "127.0.0.1", port: int = 0, path: str = "/stream.mjpg") -> None:
        if fps <= 0:
            raise ValueError("fps must be positive")
        self.source, self.period, self.quality, self.path = source, 1.0 / fps, quality, path
        self._cond = threading.Condition()
        self._jpeg = b""
        self._seq = 0
        self._frozen = False
        self._closed = threading.Event()
        self._clients: set[socket.socket] = set()
        self._httpd = ThreadingHTTPServer((host, port), self._handler())
        self._httpd.daemon_threads = True
        self.port = self._httpd.server_address[1]
        self.url = f"http://{host}:{self.port}{path}"
        self.frames_sent = 0
        self._threads = [threading.Thread(target=self._httpd.serve_forever, kwargs={"poll_interval": 0.05},
                                          name="omniact-mjpeg-http", daemon=True)]
        if source is not None:
            self._threads.append(threading.Thread(target=self._produce, name="omniact-mjpeg-source", daemon=True))

    # -- control -----------------------------------------------------------------
    def start(self) -> "MjpegServer":
        for t in self._threads:
            t.start()
        return self

    def publish(self, image: "np.ndarray") -> int:
        """Send ``image`` to every client as the next frame; returns its number."""
        from omniact_sdk.models.images import encode_jpeg

        return self.publish_jpeg(encode_jpeg(image, self.quality))

    def publish_jpeg(self, jpeg: bytes) -> int:
        with self._cond:
            if not self._frozen or not self._jpeg:
                self._jpeg = jpeg
            self._seq += 1
            self._cond.notify_all()
            return self._seq

    def freeze(self, frozen: bool = True) -> None:
        """Keep sending the last JPEG, byte for byte (frames still flow)."""
        with self._cond:
            self._frozen = frozen

    def close(self) -> None:
        """Stop serving and cut every open stream."""
        self._closed.set()
        with self._cond:
            self._cond.notify_all()
            clients = list(self._clients)
        for sock in clients:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        self._httpd.shutdown()
        self._httpd.server_close()
        for t in self._threads:
            if t.is_alive() and t is not threading.current_thread():
                t.join(timeout=2.0)

    def __enter__(self) -> "MjpegServer":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- threads -----------------------------------------------------------------
    def _produce(self) -> None:
        import time

        assert self.source is not None
        next_at = time.monotonic()
        while not self._closed.is_set():
            try:
                self.publish(self.source())
            except Exception:  # a failing source leaves a gap, like a camera that dropped a frame
                log.warning("MJPEG source failed", exc_info=True)
            next_at = max(next_at + self.period, time.monotonic())
            self._closed.wait(max(0.0, next_at - time.monotonic()))

    def _handler(self) -> type[BaseHTTPRequestHandler]:
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.0"

            def log_message(self, fmt: str, *args: object) -> None:
                log.debug("mjpeg %s", fmt % args)

            def do_GET(self) -> None:
                if self.path.split("?")[0] != server.path:
                    self.send_error(404, f"no stream here; the stream is at {server.path}")
                    return
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace; boundary={BOUNDARY}")
                self.send_header("Cache-Control", "no-cache")
                self.end_headers()
                server._stream_to(self.connection, self.wfile)

        return Handler

    def _stream_to(self, sock: socket.socket, out: "object") -> None:
        sock.settimeout(5.0)  # a client that stops reading is dropped, not waited on forever
        with self._cond:
            self._clients.add(sock)
            sent = self._seq - 1 if self._jpeg else self._seq  # a new client gets the current frame first
        try:
            while not self._closed.is_set():
                with self._cond:
                    self._cond.wait_for(lambda: self._seq > sent or self._closed.is_set(), timeout=0.5)
                    if self._closed.is_set():
                        return
                    if self._seq <= sent:
                        continue
                    sent, jpeg = self._seq, self._jpeg
                head = (f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {len(jpeg)}\r\n\r\n"
                        ).encode("ascii")
                out.write(head + jpeg + b"\r\n")  # type: ignore[attr-defined]
                out.flush()  # type: ignore[attr-defined]
                self.frames_sent += 1
        except OSError:  # the client went away
            return
        finally:
            with self._cond:
                self._clients.discard(sock)
