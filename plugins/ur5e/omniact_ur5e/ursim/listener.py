"""A TCP listener that serves each connection on a thread of its own: the
dashboard, script and URCap ports all work this way on a real controller."""

from __future__ import annotations

import socket
import threading


class ThreadedListener:
    """Subclasses implement ``_serve(sock)``; ``close()`` stops accepting."""

    def __init__(self, host: str, port: int, name: str) -> None:
        self.name = name
        self.listener = socket.create_server((host, port))
        threading.Thread(target=self._accept, daemon=True, name=f"{name}-accept").start()

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self.listener.accept()
            except OSError:  # closed
                return
            threading.Thread(target=self._serve, args=(sock,), daemon=True, name=self.name).start()

    def _serve(self, sock: socket.socket) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def close(self) -> None:
        self.listener.close()
