"""The Robotiq URCap's ASCII socket (port 63352) in front of an emulated 2F-85.

``SET <VAR> <n> [<VAR> <n> ...]`` answers ``ack``; ``GET <VAR>`` answers
``<VAR> <n>``. Registers (Robotiq 2F-85 manual): ACT activation request, GTO
go-to, ATR automatic release, STA status (0 reset, 1 activating, 3 active),
OBJ (0 moving, 1 contact while opening, 2 contact while closing, 3 at the
requested position), FLT fault code, POS actual position, PRE echo of the
requested position, SPE/FOR requested speed and force. The echo PRE follows a
SET POS only after the gripper has acknowledged it (``ack_lag``, tens of ms on
a real gripper): until then OBJ still describes the previous request.
"""

from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

from .listener import ThreadedListener

# Robotiq fault codes (gFLT)
FLT_NONE, FLT_ACTION_DELAYED, FLT_NOT_ACTIVATED, FLT_OVERCURRENT = 0x00, 0x05, 0x07, 0x0E
OPEN_COUNT, CLOSED_COUNT = 3, 228  # where a real 2F-85's fingers end, not 0 and 255
STROKE = 0.085  # m between the pads, open


def count_to_width(count: float) -> float:
    f = (min(max(count, OPEN_COUNT), CLOSED_COUNT) - OPEN_COUNT) / (CLOSED_COUNT - OPEN_COUNT)
    return STROKE * (1.0 - f)


def width_to_count(width: float) -> float:
    return OPEN_COUNT + (1.0 - max(0.0, min(STROKE, width)) / STROKE) * (CLOSED_COUNT - OPEN_COUNT)


@dataclass
class GripperModel:
    ack_lag: float = 0.02  # s from SET POS to PRE == POS
    activation_time: float = 0.5  # s; a real 2F-85 takes about 1.5 s (it strokes once)
    full_stroke_time: float = 0.7  # s at SPE 255, open to closed
    # where an object stops the fingers: returns the width (m) of what is between them, or None
    obstacle: Callable[[], Optional[float]] = lambda: None
    regs: dict = field(default_factory=lambda: {"ACT": 0, "GTO": 0, "ATR": 0, "ARD": 0, "MOD": 0, "STA": 0,
                                                "OBJ": 0, "FLT": 0, "POS": 0, "PRE": 0, "SPE": 0, "FOR": 0,
                                                "LBP": 0, "LRD": 0, "LBL": 0, "LGN": 0, "MSC": 0})
    # MuJoCo fingers (``command_fingers(width, force)``, ``finger_width()``, ``finger_speed()``,
    # ``holding()``); None: the fingers are kinematic and ``obstacle`` stops them
    fingers: Any = None
    pos: float = float(OPEN_COUNT)
    _requested: Optional[tuple[int, float]] = None  # (position, time acknowledged)
    _activating_until: float = 0.0
    _commanded_at: float = 0.0
    lock: threading.Lock = field(default_factory=threading.Lock)

    def set(self, var: str, value: int, now: float) -> None:
        r = self.regs
        if var == "ACT":
            if value and not r["ACT"]:
                r["STA"], r["FLT"] = 1, FLT_NONE
                self._activating_until = now + self.activation_time
            elif not value:
                r["STA"], r["GTO"], r["OBJ"], r["FLT"] = 0, 0, 0, FLT_NONE
            r["ACT"] = 1 if value else 0
        elif var == "GTO":
            if value and not r["ACT"]:
                r["FLT"] = FLT_NOT_ACTIVATED
                return
            if value and r["STA"] == 1:
                r["FLT"] = FLT_ACTION_DELAYED
                return
            r["GTO"] = 1 if value else 0
        elif var == "POS":
            self._requested = (max(0, min(255, value)), now + self.ack_lag)
        elif var in ("SPE", "FOR"):
            r[var] = max(0, min(255, value))
        elif var in r:
            r[var] = value

    def tick(self, now: float, dt: float) -> None:
        r = self.regs
        if r["STA"] == 1 and now >= self._activating_until:
            r["STA"] = 3
        if self._requested is not None and now >= self._requested[1]:
            r["PRE"] = self._requested[0]
            self._requested = None
            if r["GTO"] and r["STA"] == 3:
                r["OBJ"] = 0
                self._commanded_at = now
        if self.fingers is not None:
            self._tick_physical(now)
            return
        if not (r["STA"] == 3 and r["GTO"]):
            r["POS"] = round(self.pos)
            return
        goal = min(max(r["PRE"], OPEN_COUNT), CLOSED_COUNT)
        rate = (CLOSED_COUNT - OPEN_COUNT) / self.full_stroke_time * max(r["SPE"], 1) / 255.0
        if abs(goal - self.pos) < 0.5:
            self.pos = float(goal)
            if r["OBJ"] == 0:
                r["OBJ"] = 3
        else:
            closing = goal > self.pos
            nxt = min(goal, self.pos + rate * dt) if closing else max(goal, self.pos - rate * dt)
            blocked = self.obstacle() if closing else None
            if blocked is not None and nxt >= width_to_count(blocked):
                self.pos = max(self.pos, width_to_count(blocked))
                r["OBJ"] = 2
            else:
                self.pos = nxt
                if r["OBJ"] in (2, 3) and not closing:
                    r["OBJ"] = 0
                elif r["OBJ"] != 2:
                    r["OBJ"] = 0
        r["POS"] = round(self.pos)

    def _tick_physical(self, now: float) -> None:
        r, f = self.regs, self.fingers
        if r["STA"] == 3 and r["GTO"]:
            goal = min(max(r["PRE"], OPEN_COUNT), CLOSED_COUNT)
            force = 20.0 + r["FOR"] / 255.0 * 215.0  # 2F-85: 20-235 N
            target = count_to_width(goal)
            if goal == CLOSED_COUNT:
                target = 0.0  # closing "all the way": the force limit, not the set-point, grips
            f.command_fingers(target, force)
            self.pos = width_to_count(f.finger_width())
            at_goal = abs(self.pos - goal) < 2.0
            if r["OBJ"] == 0 and now - self._commanded_at > 0.05 and f.finger_speed() < 0.002:
                # Stalled: on an object if both pads touch one (MuJoCo contacts), else at the end of travel.
                if f.holding() and not at_goal:
                    r["OBJ"] = 2 if goal > self.pos else 1
                else:
                    r["OBJ"] = 3
                    self.pos = float(goal) if goal in (OPEN_COUNT, CLOSED_COUNT) else self.pos
        else:
            self.pos = width_to_count(f.finger_width())
        r["POS"] = round(self.pos)

    def width(self) -> float:
        return count_to_width(self.pos)

    def holding(self) -> bool:
        return self.regs["OBJ"] in (1, 2)


class URCapServer(ThreadedListener):
    def __init__(self, host: str, port: int, model: GripperModel) -> None:
        self.model = model
        super().__init__(host, port, "urcap")


    def handle(self, line: str) -> str:
        parts = line.split()
        m = self.model
        with m.lock:
            now = time.monotonic()
            # The URCap's own preamble names auto-release direction ARD; some clients write ADR.
            parts = ["ARD" if p == "ADR" else p for p in parts]
            if len(parts) >= 3 and parts[0] == "SET" and len(parts) % 2 == 1:
                pairs = list(zip(parts[1::2], parts[2::2]))
                if not all(k in m.regs and v.lstrip("-").isdigit() for k, v in pairs):
                    return "?"
                for k, v in pairs:
                    m.set(k, int(v), now)
                return "ack"
            if len(parts) == 2 and parts[0] == "GET" and parts[1] in m.regs:
                return f"{parts[1]} {m.regs[parts[1]]}"
        return "?"

    def _serve(self, sock: socket.socket) -> None:
        with sock:
            try:
                for raw in sock.makefile("rb"):
                    sock.sendall((self.handle(raw.decode("ascii", "replace").strip()) + "\n").encode())
            except OSError:
                return

