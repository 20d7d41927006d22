"""The gripper end of the registers, for stand-ins: what a 2F-85 does with an
action request and what its status says, with the acknowledgement lag of a
real one (a request takes effect, and gPR echoes it, ``ack_lag`` s after it
was written; until then the status still describes the previous request).

- :class:`SimulatedFingers`: kinematic fingers with end stops short of 0 and
  255, an object that stops them, and injectable faults.
- :class:`DeviceFingers`: the registers served by any HAL :class:`Gripper`,
  for example the MuJoCo sim gripper.
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from typing import Optional

from omniact_sdk.hal import Gripper

from .calibration import Calibration
from .registers import MAJOR_FAULTS, ActionRequest, GripperStatus, ObjectStatus, Status

__all__ = ["DeviceFingers", "FingerModel", "SimulatedFingers"]


class FingerModel(ABC):
    """Thread-safe register bank; subclasses say what a request does."""

    def __init__(self, ack_lag: float = 0.02, activation_time: float = 0.05) -> None:
        self.ack_lag, self.activation_time = ack_lag, activation_time
        self.lock = threading.RLock()
        self.request = ActionRequest()  # as last written
        self._applied = ActionRequest()
        self._pending: list[tuple[float, ActionRequest]] = []
        self.sta = GripperStatus.RESET
        self.obj = ObjectStatus.MOVING
        self.flt = 0
        self._active_at: Optional[float] = None
        self._t = time.monotonic()

    def write(self, request: ActionRequest) -> None:
        with self.lock:
            self._advance(time.monotonic())
            self.request = request
            self._pending.append((time.monotonic() + self.ack_lag, request))

    def status(self) -> Status:
        with self.lock:
            self._advance(time.monotonic())
            a = self._applied
            return Status(act=a.act, gto=a.gto, sta=self.sta, obj=self.obj, flt=self.flt, echo=a.position,
                          position=self.position(), current=self.current())

    def inject_fault(self, code: int) -> None:
        """The gripper reports ``code`` now; a major fault stops the fingers until a reset."""
        with self.lock:
            self._advance(time.monotonic())
            self.flt = code
            if code in MAJOR_FAULTS:
                self._halt()

    def _advance(self, now: float) -> None:
        while self._pending and self._pending[0][0] <= now:
            at, req = self._pending.pop(0)
            self._move(at)
            self._take(req, at)
        self._move(now)

    def _take(self, req: ActionRequest, at: float) -> None:
        prev, self._applied = self._applied, req
        if not req.act:
            self.sta, self.flt, self._active_at = GripperStatus.RESET, 0, None
            self.obj = ObjectStatus.MOVING
            self._halt()
            return
        if not prev.act:
            self.sta, self._active_at = GripperStatus.ACTIVATING, at + self.activation_time
        if req.gto and self.sta != GripperStatus.ACTIVE:
            self.flt = 0x05 if self.sta == GripperStatus.ACTIVATING else 0x07
            return
        if self.flt in MAJOR_FAULTS:
            return
        if req.gto:
            self.obj = ObjectStatus.MOVING
            self._go(req)
        else:
            self._halt()

    def _move(self, now: float) -> None:
        if self._active_at is not None and now >= self._active_at and self.sta == GripperStatus.ACTIVATING:
            self.sta, self._active_at = GripperStatus.ACTIVE, None
            if self.flt == 0x05:
                self.flt = 0
        dt, self._t = max(0.0, now - self._t), now
        if self.sta == GripperStatus.ACTIVE and self._applied.gto and self.flt not in MAJOR_FAULTS:
            self.obj = self._step(dt, self.obj)

    @abstractmethod
    def _go(self, req: ActionRequest) -> None:
        """Start moving towards req.position with req.speed and req.force."""

    @abstractmethod
    def _halt(self) -> None:
        """Stop the fingers where they are."""

    @abstractmethod
    def _step(self, dt: float, obj: int) -> int:
        """Advance the fingers by ``dt`` s; return gOBJ."""

    @abstractmethod
    def position(self) -> int: ...

    def current(self) -> int:
        return 0


class SimulatedFingers(FingerModel):
    """Fingers at ``counts_per_second`` (full speed), stopping at the mechanical
    ends ``open_end``/``closed_end`` and on an object at ``object_at``."""

    def __init__(self, *, ack_lag: float = 0.02, activation_time: float = 0.05, counts_per_second: float = 1200.0,
                 open_end: int = 3, closed_end: int = 228, object_at: Optional[int] = None,
                 start: Optional[int] = None) -> None:
        super().__init__(ack_lag, activation_time)
        self.counts_per_second = counts_per_second
        self.open_end, self.closed_end = open_end, closed_end
        self.object_at = object_at
        self.pos = float(open_end if start is None else start)
        self._moving = False
        #: (count, code): the fault the fingers raise when they pass ``count``.
        self.fault_at: Optional[tuple[int, int]] = None

    def place_object(self, count: Optional[int]) -> None:
        with self.lock:
            self.object_at = count

    def _go(self, req: ActionRequest) -> None:
        self._moving = True

    def _halt(self) -> None:
        self._moving = False

    def _step(self, dt: float, obj: int) -> int:
        if not self._moving:
            return obj
        req = self._applied
        goal = float(min(max(req.position, self.open_end), self.closed_end))
        rate = self.counts_per_second * (0.2 + 0.8 * req.speed / 255)
        closing = goal > self.pos
        nxt = min(goal, self.pos + rate * dt) if closing else max(goal, self.pos - rate * dt)
        if self.fault_at is not None and min(self.pos, nxt) <= self.fault_at[0] <= max(self.pos, nxt):
            self.pos, (_, self.flt) = float(self.fault_at[0]), self.fault_at
            self.fault_at = None
            self._moving = self.flt not in MAJOR_FAULTS
            return ObjectStatus.MOVING
        if closing and self.object_at is not None and self.pos <= self.object_at <= nxt:
            self.pos, self._moving = float(self.object_at), False
            return ObjectStatus.CONTACT_CLOSING
        self.pos = nxt
        if nxt == goal:
            self._moving = False
            return ObjectStatus.AT_POSITION
        return ObjectStatus.MOVING

    def position(self) -> int:
        return round(self.pos)

    def current(self) -> int:
        if self._moving:
            return 25  # x 10 mA
        if self.obj == ObjectStatus.CONTACT_CLOSING and self._applied.gto:
            return 5 + self._applied.force // 4
        return 0


class DeviceFingers(FingerModel):
    """The registers of a 2F-85 served by a HAL gripper (active, owned by the
    caller): rPR maps to a width over 0-255 of its ``max_width``, rFR to a
    force over its force range; gOBJ comes from its ``moving``/``holding``."""

    def __init__(self, gripper: Gripper, *, ack_lag: float = 0.02, activation_time: float = 0.05) -> None:
        super().__init__(ack_lag, activation_time)
        self.gripper = gripper
        self.calibration = Calibration(0, 255, gripper.config.max_width)
        self._commanded = False

    def _go(self, req: ActionRequest) -> None:
        cfg = self.gripper.config
        force = cfg.min_force + req.force / 255 * (cfg.max_force - cfg.min_force)
        self.gripper.move_to(self.calibration.width(req.position), force=force, wait=False)
        self._commanded = True

    def _halt(self) -> None:
        if self._commanded:
            self.gripper.stop()
            self._commanded = False

    def _step(self, dt: float, obj: int) -> int:
        if not self._commanded:
            return obj
        st = self.gripper.get_state()
        if st.moving:
            return ObjectStatus.MOVING
        if st.holding:
            closing = self._applied.position >= self.calibration.count(st.width)
            return ObjectStatus.CONTACT_CLOSING if closing else ObjectStatus.CONTACT_OPENING
        return ObjectStatus.AT_POSITION

    def position(self) -> int:
        return self.calibration.count(self.gripper.get_state().width)
