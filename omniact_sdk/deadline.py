"""Wall-clock deadlines over a whole network exchange.

A socket timeout bounds each read, not the exchange: a server that drips one
header byte a second keeps every read short and the request alive for ever.
:class:`SocketDeadline` shuts the socket down when the deadline passes, which
ends any read or write in progress at once, whatever stage the exchange is in
(status line, headers, body). The caller asks :attr:`SocketDeadline.fired` to
tell that from a peer that closed by itself.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Optional

__all__ = ["SocketDeadline"]


class SocketDeadline:
    """Shuts ``sock`` down at ``at`` (a ``time.monotonic()`` value) unless cancelled first.

    Use as a context manager around everything that reads or writes ``sock``."""

    def __init__(self, sock: socket.socket, at: float) -> None:
        self.sock = sock
        self.at = at
        self.fired = False
        self._lock = threading.Lock()
        self._done = False
        self._timer: Optional[threading.Timer] = None

    def start(self) -> "SocketDeadline":
        self._timer = threading.Timer(max(0.0, self.at - time.monotonic()), self._fire)
        self._timer.daemon = True
        self._timer.start()
        return self

    def _fire(self) -> None:
        with self._lock:
            if self._done:
                return
            self.fired = True
        try:
            # The plain socket's shutdown, also for an SSL socket: it unblocks a read in
            # another thread without touching the TLS state that read is using.
            socket.socket.shutdown(self.sock, socket.SHUT_RDWR)
        except OSError:
            pass

    def cancel(self) -> None:
        with self._lock:
            self._done = True
        if self._timer is not None:
            self._timer.cancel()

    def left(self) -> float:
        return self.at - time.monotonic()

    def __enter__(self) -> "SocketDeadline":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.cancel()
