"""Robotiq 2F-85 through the Robotiq URCap's ASCII socket (port 63352 on the
UR controller): ``SET <VAR> <value> [...]`` answers ``ack``; ``GET <VAR>``
answers ``<VAR> <value>``. POS 0 is fully open, 255 fully closed; OBJ 2 means
the fingers stopped on an object while closing."""

from __future__ import annotations

import socket
import threading
import time
from typing import Any, ClassVar

from pydantic import Field

from omniact_sdk.hal import (
    DeviceConfig, DeviceNotConnectedError, DeviceTimeoutError, Gripper, GripperCommand, GripperConfig, GripperState,
)

URCAP_PORT = 63352


class Robotiq2F85Config(GripperConfig):
    host: str = Field(description="UR controller address (the URCap serves the socket)")
    port: int = Field(default=URCAP_PORT, ge=1, le=65535)
    timeout: float = Field(default=2.0, gt=0, description="per request, seconds")
    move_timeout: float = Field(default=5.0, gt=0)
    speed: int = Field(default=255, ge=0, le=255, description="finger speed register (0-255)")


class URCapSocket:
    """One request/response line protocol client; thread-safe."""

    def __init__(self, host: str, port: int, timeout: float) -> None:
        try:
            self._sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise DeviceNotConnectedError(f"Robotiq URCap socket {host}:{port}: {exc}") from None
        self._sock.settimeout(timeout)
        self._lock = threading.Lock()
        self._buf = b""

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
                raise DeviceTimeoutError(f"Robotiq URCap: no answer to {line!r}") from None
            except OSError as exc:
                raise DeviceNotConnectedError(f"Robotiq URCap: {exc}") from None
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

    def close(self) -> None:
        try:
            self._sock.close()
        except OSError:
            pass


class Robotiq2F85(Gripper):
    kind: ClassVar[str] = "gripper"
    Config: ClassVar[type[DeviceConfig]] = Robotiq2F85Config
    config: Robotiq2F85Config

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._io: URCapSocket | None = None

    def _on_configure(self) -> None:
        cfg = self.config
        self._io = URCapSocket(cfg.host, cfg.port, cfg.timeout)

    def _on_activate(self) -> None:
        assert self._io is not None
        if self._io.get("STA") != 3:
            self._io.set(ACT=1)
            end = time.monotonic() + self.config.move_timeout
            while self._io.get("STA") != 3:
                if time.monotonic() > end:
                    raise DeviceTimeoutError(f"{self.name}: gripper did not finish activation")
                time.sleep(0.05)
        self._io.set(GTO=1)

    def _on_cleanup(self) -> None:
        if self._io is not None:
            self._io.close()
            self._io = None

    # width (m) <-> position register: 0 = open (max_width), 255 = closed
    def _to_pos(self, width: float) -> int:
        return max(0, min(255, round((1.0 - width / self.config.max_width) * 255)))

    def _to_width(self, pos: int) -> float:
        return (1.0 - pos / 255.0) * self.config.max_width

    def _to_force(self, force: float) -> int:
        cfg = self.config
        return max(0, min(255, round((force - cfg.min_force) / (cfg.max_force - cfg.min_force) * 255)))

    def _do_move(self, width: float, force: float, wait: bool) -> GripperCommand:
        assert self._io is not None
        target, grip = self._to_pos(width), self._to_force(force)
        self._io.set(POS=target, SPE=self.config.speed, FOR=grip, GTO=1)
        if wait:
            end = time.monotonic() + self.config.move_timeout
            while self._io.get("OBJ") == 0:  # 0: fingers moving
                if time.monotonic() > end:
                    raise DeviceTimeoutError(f"{self.name}: fingers still moving after {self.config.move_timeout} s")
                time.sleep(0.01)
        # What the registers can express: 256 steps of width and of force.
        cfg = self.config
        return GripperCommand(width=self._to_width(target),
                              force=cfg.min_force + grip / 255.0 * (cfg.max_force - cfg.min_force))

    def _do_stop(self) -> None:
        if self._io is not None:
            self._io.set(GTO=0)

    def _do_state(self) -> GripperState:
        assert self._io is not None
        obj = self._io.get("OBJ")
        return GripperState(width=self._to_width(self._io.get("POS")), holding=obj in (1, 2), moving=obj == 0,
                            timestamp=time.monotonic())
