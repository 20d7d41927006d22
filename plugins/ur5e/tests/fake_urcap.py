"""A stand-in for the Robotiq URCap socket server (the gripper and UR
controller cannot exist here). It speaks the real ASCII protocol on loopback
and moves the fingers at a finite speed, stopping on a simulated object."""

from __future__ import annotations

import socketserver
import threading
import time


class FakeGripper:
    def __init__(self, object_at: int | None = None) -> None:
        self.regs = {"ACT": 0, "GTO": 0, "STA": 0, "POS": 0, "PRE": 0, "SPE": 255, "FOR": 150, "OBJ": 3}
        self.object_at = object_at  # finger position where an object blocks closing
        self.lock = threading.Lock()
        self._last = time.monotonic()

    def tick(self) -> None:
        now = time.monotonic()
        dt, self._last = now - self._last, now
        r = self.regs
        if r["ACT"] and r["STA"] != 3:
            r["STA"] = 3
        if not (r["STA"] == 3 and r["GTO"]):
            return
        goal, pos = r["PRE"], r["POS"]
        step = max(1, int(dt * 800))  # about 0.3 s from open to closed
        if pos == goal:
            r["OBJ"] = 3
            return
        nxt = min(goal, pos + step) if goal > pos else max(goal, pos - step)
        if self.object_at is not None and goal > pos and nxt >= self.object_at:
            r["POS"], r["OBJ"] = self.object_at, 2
            return
        r["POS"], r["OBJ"] = nxt, 0

    def handle(self, line: str) -> str:
        with self.lock:
            self.tick()
            parts = line.split()
            if len(parts) >= 3 and parts[0] == "SET" and len(parts) % 2 == 1:
                for var, val in zip(parts[1::2], parts[2::2]):
                    if var == "POS":
                        self.regs["PRE"] = int(val)
                        self.regs["OBJ"] = 0 if int(val) != self.regs["POS"] else 3
                    else:
                        self.regs[var] = int(val)
                return "ack"
            if len(parts) == 2 and parts[0] == "GET" and parts[1] in self.regs:
                return f"{parts[1]} {self.regs[parts[1]]}"
            return "?"


class FakeURCap:
    def __init__(self, gripper: FakeGripper | None = None) -> None:
        self.gripper = gripper or FakeGripper()
        fake = self.gripper

        class Handler(socketserver.StreamRequestHandler):
            def handle(self) -> None:
                for raw in self.rfile:
                    self.wfile.write((fake.handle(raw.decode().strip()) + "\n").encode())

        self.server = socketserver.ThreadingTCPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.port = self.server.server_address[1]
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()
