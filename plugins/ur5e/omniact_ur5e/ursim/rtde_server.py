"""RTDE protocol v2 server (UR's RTDE guide; ur_rtde's ``src/rtde.cpp``):
packages are ``uint16 size, uint8 type, payload``, big-endian. The client
negotiates the version (V), asks the controller version (v), sets up one
output recipe (O: frequency + names) and input recipes (I: names), then
starts (S) or pauses (P) the stream of data packages (U)."""

from __future__ import annotations

import os
import socket
import sys
import struct
import threading
import time
from typing import Any, Callable

from . import rtde_types
from .controller import Controller

V, v_, M, U, O, I, S, P = (ord(c) for c in "VvMUOISP")
CONTROLLER_VERSION = (5, 11, 1, 108318)
_DEBUG = bool(os.environ.get("OMNIACT_URSIM_DEBUG"))


class RTDESession:
    """One client connection."""

    def __init__(self, sock: socket.socket, ctrl: Controller, read_state: Callable[[str], Any],
                 silent_after_version: bool) -> None:
        self.sock = sock
        self.ctrl = ctrl
        self.read_state = read_state
        self.silent = silent_after_version
        self.out_names: list[str] = []
        self.out_types: list[str] = []
        self.period = 0.002
        self.next_due = 0.0
        self.inputs: dict[int, tuple[list[str], list[str]]] = {}
        self.started = False
        self.alive = True
        self.send_lock = threading.Lock()
        self.sent = 0

    def send(self, kind: int, payload: bytes = b"") -> None:
        with self.send_lock:
            self.sock.sendall(struct.pack(">HB", 3 + len(payload), kind) + payload)

    def serve(self, inputs_in_use: Callable[[list[str], "RTDESession"], bool]) -> None:
        buf = b""
        try:
            while self.alive:
                data = self.sock.recv(65536)
                if not data:
                    break
                buf += data
                while len(buf) >= 3:
                    size, kind = struct.unpack(">HB", buf[:3])
                    if len(buf) < size:
                        break
                    payload, buf = buf[3:size], buf[size:]
                    self.handle(kind, payload, inputs_in_use)
        except OSError:
            pass
        finally:
            self.alive = False
            self.started = False
            try:
                self.sock.close()
            except OSError:
                pass

    def handle(self, kind: int, payload: bytes, inputs_in_use: Callable[[list[str], "RTDESession"], bool]) -> None:
        if _DEBUG and kind != U:
            print(f"rtde <- {chr(kind)} {payload!r}", file=sys.stderr, flush=True)
        if kind == V:
            version = struct.unpack(">H", payload[:2])[0]
            self.send(V, struct.pack(">B", 1 if version in (1, 2) else 0))
            return
        if self.silent:  # a peer that handshakes, then never answers again
            return
        if kind == v_:
            self.send(v_, struct.pack(">IIII", *CONTROLLER_VERSION))
        elif kind == O:
            freq = struct.unpack(">d", payload[:8])[0]
            names = [n for n in payload[8:].decode("ascii").split(",") if n]
            types = [rtde_types.type_of(n) or "NOT_FOUND" for n in names]
            if _DEBUG:
                print(f"rtde O unknown: {[n for n, t in zip(names, types) if t == 'NOT_FOUND']}", file=sys.stderr)
            if "NOT_FOUND" not in types and 0 < freq <= 500:
                self.out_names, self.out_types = names, types
                self.period = 1.0 / freq
            self.send(O, struct.pack(">B", 1) + ",".join(types).encode("ascii"))
        elif kind == I:
            names = [n for n in payload.decode("ascii").split(",") if n]
            types = [rtde_types.type_of(n) if n.startswith(("input_", "standard_", "configurable_", "tool_digital",
                                                              "speed_slider", "external_force"))
                     else None for n in names]
            types = [t or "NOT_FOUND" for t in types]
            if "NOT_FOUND" in types:
                self.send(I, struct.pack(">B", 0) + ",".join(types).encode("ascii"))
                return
            if inputs_in_use(names, self):
                self.send(I, struct.pack(">B", 0) + ",".join("IN_USE" for _ in names).encode("ascii"))
                return
            rid = len(self.inputs) + 1
            self.inputs[rid] = (names, types)
            self.send(I, struct.pack(">B", rid) + ",".join(types).encode("ascii"))
        elif kind == S:
            self.started = bool(self.out_names)
            self.next_due = 0.0
            self.send(S, struct.pack(">B", 1 if self.started else 0))
        elif kind == P:
            self.started = False
            self.send(P, struct.pack(">B", 1))
        elif kind == U:
            rid = payload[0]
            if rid in self.inputs:
                names, types = self.inputs[rid]
                values = rtde_types.unpack(types, payload[1:])
                self.write_inputs(names, values)
        elif kind == M:
            pass  # text messages from the client: nothing to do

    def write_inputs(self, names: list[str], values: list[Any]) -> None:
        c = self.ctrl
        with c.lock:
            for n, val in zip(names, values):
                if n.startswith("input_int_register_"):
                    c.in_int[int(n.rsplit("_", 1)[1])] = int(val)
                elif n.startswith("input_double_register_"):
                    c.in_double[int(n.rsplit("_", 1)[1])] = float(val)
                elif n == "speed_slider_fraction":
                    c.speed_slider = float(val)

    def push(self, now: float) -> None:
        """Send one data package if this session's period is due."""
        if not self.started or now < self.next_due:
            return
        self.next_due = now + self.period if now - self.next_due > self.period else self.next_due + self.period
        values = [self.read_state(n) for n in self.out_names]
        payload = struct.pack(">B", 1) + rtde_types.pack(self.out_types, values)
        try:
            self.send(U, payload)
            self.sent += 1
        except OSError:
            self.alive = False
            self.started = False


class RTDEServer:
    def __init__(self, host: str, port: int, ctrl: Controller, read_state: Callable[[str], Any],
                 silent_after_version: bool = False) -> None:
        self.ctrl = ctrl
        self.read_state = read_state
        self.silent = silent_after_version
        self.sessions: list[RTDESession] = []
        self.lock = threading.Lock()
        self.listener = socket.create_server((host, port), reuse_port=False)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        threading.Thread(target=self._accept, daemon=True, name="rtde-accept").start()

    def _in_use(self, names: list[str], me: RTDESession) -> bool:
        # a register may be written by one client only (the controller answers IN_USE)
        wanted = {n for n in names if "register" in n}
        with self.lock:
            for s in self.sessions:
                if s is me or not s.alive:
                    continue
                for other, _ in s.inputs.values():
                    if wanted & set(other):
                        return True
        return False

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self.listener.accept()
            except OSError:
                return
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(None)
            session = RTDESession(sock, self.ctrl, self.read_state, self.silent)
            with self.lock:
                self.sessions = [s for s in self.sessions if s.alive] + [session]
            threading.Thread(target=session.serve, args=(self._in_use,), daemon=True, name="rtde-session").start()

    def push(self, now: float) -> None:
        with self.lock:
            sessions = list(self.sessions)
        for s in sessions:
            if s.alive:
                s.push(now)

    def close(self) -> None:
        self.listener.close()
        with self.lock:
            for s in self.sessions:
                s.alive = False
                try:
                    s.sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
