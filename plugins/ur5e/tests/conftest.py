"""Fixtures: the UR controller emulator (``omniact-ursim``, its own process;
ur_rtde's constructors hold the GIL) and a minimal in-process URCap socket
stand-in for driver-only gripper tests."""

from __future__ import annotations

import socketserver
import threading
import time
from types import SimpleNamespace
from typing import Callable, Iterator

import pytest

from omniact_ur5e.ursim.launch import URSim, start_ursim

# Fast, still realistic: the unlock delay and gripper activation are shortened, nothing else.
FAST = ("--unlock-delay", "0.3", "--activation-time", "0.1")


@pytest.fixture
def make_ursim() -> Iterator[Callable[..., URSim]]:
    made: list[URSim] = []

    def factory(*args: str) -> URSim:
        sim = start_ursim(args=(*FAST, *args))
        made.append(sim)
        return sim

    yield factory
    for sim in made:
        sim.close()


@pytest.fixture
def ursim(make_ursim: Callable[..., URSim]) -> URSim:
    return make_ursim()


@pytest.fixture(scope="module")
def shared_ursim() -> Iterator[URSim]:
    sim = start_ursim(args=FAST)
    yield sim
    sim.close()


class FakeGripper:
    """Registers of a gripper that acknowledges at once (no lag): for driver-only checks."""

    def __init__(self, object_at: int | None = None) -> None:
        self.regs = {"ACT": 0, "GTO": 0, "STA": 0, "POS": 0, "PRE": 0, "SPE": 255, "FOR": 150, "OBJ": 3, "FLT": 0}
        self.object_at = object_at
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
        step = max(1, int(dt * 800))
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


@pytest.fixture
def make_fake_urcap() -> Iterator[Callable[..., FakeURCap]]:
    made: list[FakeURCap] = []

    def factory(object_at: int | None = None) -> FakeURCap:
        server = FakeURCap(FakeGripper(object_at))
        made.append(server)
        return server

    yield factory
    for s in made:
        s.close()


# -- the MuJoCo desk as the UR controller sees it (for --world tabletop) -------------------


@pytest.fixture
def desk() -> SimpleNamespace:
    """Seed, camera size, detector colours and the calibrated_grasp settings of the
    emulator's MuJoCo desk, in the UR controller's base frame."""
    from omniact_ur5e.ursim.mujoco_world import COLORS, HEIGHT, WIDTH, desk_calibration

    return SimpleNamespace(seed=0, width=WIDTH, height=HEIGHT, colors=COLORS, calibration=desk_calibration)
