"""The Robotiq URCap's ASCII socket on the UR controller (port 63352):
``SET <VAR> <value> [<VAR> <value> ...]`` answers ``ack``, ``GET <VAR>``
answers ``<VAR> <value>``. The URCap mirrors the gripper's registers under
short names: ACT GTO ATR ARD POS (rPR when set, gPO when read) SPE FOR, and
read-only STA OBJ FLT PRE (gPR, the echo)."""

from __future__ import annotations

import socket
import threading
from typing import Optional

from omniact_sdk.hal import DeviceNotConnectedError, DeviceTimeoutError

from .registers import ActionRequest, Status

__all__ = ["URCAP_PORT", "URCapTransport"]

URCAP_PORT = 63352


class URCapTransport:
    """One request/response line client; thread-safe."""

    def __init__(self, host: str, port: int = URCAP_PORT, timeout: float = 2.0) -> None:
        self.host, self.port = host, port
        try:
            self._sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise DeviceNotConnectedError(f"Robotiq URCap socket {host}:{port}: {exc}") from None
        self._sock.settimeout(timeout)
        self._lock = threading.Lock()
        self._buf = b""
        self._sent: Optional[ActionRequest] = None

    def request(self, line: str) -> str:
        with self._lock:
            try:
                self._sock.sendall(line.encode("ascii") + b"\n")
                while b"\n" not in self._buf:
                    chunk = self._sock.recv(1024)
                    if not chunk:
                        raise DeviceNotConnectedError("Robotiq URCap closed the connection")
                    self._buf += chunk
            except socket.timeout:
                raise DeviceTimeoutError(f"Robotiq URCap {self.host}:{self.port}: no answer to {line!r}") from None
            except OSError as exc:
                raise DeviceNotConnectedError(f"Robotiq URCap {self.host}:{self.port}: {exc}") from None
            reply, self._buf = self._buf.split(b"\n", 1)
            return reply.decode("ascii", "replace").strip()

    def set(self, **values: int) -> None:
        line = "SET " + " ".join(f"{k} {int(v)}" for k, v in values.items())
        reply = self.request(line)
        if reply != "ack":
            raise DeviceNotConnectedError(f"Robotiq URCap refused {line!r}: {reply!r}")

    def get(self, var: str) -> int:
        reply = self.request(f"GET {var}")
        name, _, value = reply.partition(" ")
        if name != var or not value.strip().lstrip("-").isdigit():
            raise DeviceNotConnectedError(f"Robotiq URCap: unexpected answer {reply!r} to GET {var}")
        return int(value)

    # -- RobotiqTransport --------------------------------------------------
    def write(self, request: ActionRequest) -> None:
        values = {"ACT": int(request.act), "ATR": int(request.atr), "ARD": int(request.ard),
                  "POS": request.position, "SPE": request.speed, "FOR": request.force, "GTO": int(request.gto)}
        prev = self._sent
        if prev is not None:  # send what changed, GTO last, as the reference clients do
            old = {"ACT": int(prev.act), "ATR": int(prev.atr), "ARD": int(prev.ard), "POS": prev.position,
                   "SPE": prev.speed, "FOR": prev.force, "GTO": int(prev.gto)}
            values = {k: v for k, v in values.items() if old[k] != v or k == "GTO"}
        self.set(**values)
        self._sent = request

    def read(self) -> Status:
        g = self.get
        return Status(act=bool(g("ACT")), gto=bool(g("GTO")), sta=g("STA"), obj=g("OBJ"), flt=g("FLT"),
                      echo=g("PRE"), position=g("POS"))

    def close(self) -> None:
        try:
            self._sock.close()
        except OSError:
            pass
