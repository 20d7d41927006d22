"""A stand-in for the Robotiq URCap's socket server (port 63352 on a UR
controller) over a :class:`FingerModel`, on loopback: the real ASCII
protocol, and the gripper's acknowledgement lag behind it (a ``SET POS``
is answered ``ack`` at once; ``PRE`` echoes it, and ``OBJ`` describes it,
only once the gripper has taken it)."""

from __future__ import annotations

import dataclasses
import socketserver
import threading
from typing import Optional

from .fingers import FingerModel, SimulatedFingers

__all__ = ["URCapPeer"]

# URCap variable -> ActionRequest field
_WRITABLE = {"ACT": "act", "GTO": "gto", "ATR": "atr", "ARD": "ard", "POS": "position", "SPE": "speed",
             "FOR": "force"}


class URCapPeer:
    def __init__(self, model: Optional[FingerModel] = None, host: str = "127.0.0.1", port: int = 0) -> None:
        self.model = model or SimulatedFingers()
        self.lines: list[str] = []  # every request line, in order
        peer = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self) -> None:
                for raw in self.rfile:
                    self.wfile.write((peer.handle(raw.decode("ascii", "replace").strip()) + "\n").encode())

        self.server = socketserver.ThreadingTCPServer((host, port), Handler)
        self.server.daemon_threads = True
        self.host, self.port = self.server.server_address[:2]
        self._thread = threading.Thread(target=self.server.serve_forever, args=(0.05,), name="urcap-peer",
                                        daemon=True)
        self._thread.start()

    def handle(self, line: str) -> str:
        self.lines.append(line)
        parts = line.split()
        if len(parts) >= 3 and parts[0] == "SET" and len(parts) % 2 == 1:
            changes = {}
            for var, val in zip(parts[1::2], parts[2::2]):
                if var not in _WRITABLE or not val.isdigit():
                    return "?"
                field = _WRITABLE[var]
                changes[field] = bool(int(val)) if field in ("act", "gto", "atr", "ard") else int(val)
            with self.model.lock:
                self.model.write(dataclasses.replace(self.model.request, **changes))
            return "ack"
        if len(parts) == 2 and parts[0] == "GET":
            s = self.model.status()
            values = {"ACT": int(s.act), "GTO": int(s.gto), "STA": s.sta, "OBJ": s.obj, "FLT": s.flt,
                      "PRE": s.echo, "POS": s.position, "SPE": self.model.request.speed,
                      "FOR": self.model.request.force, "ATR": int(self.model.request.atr)}
            if parts[1] in values:
                return f"{parts[1]} {values[parts[1]]}"
        return "?"

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()

    def __enter__(self) -> "URCapPeer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

