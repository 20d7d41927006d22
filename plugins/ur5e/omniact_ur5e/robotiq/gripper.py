"""The Robotiq 2F-85 logic, written once over any :class:`RobotiqTransport`.

- Activation resets first when the gripper is not active or reports a fault
  (rACT 0, rATR 0, wait gSTA 0), then sets rACT and waits for gSTA 3: a reset
  is the only way to clear a major fault.
- A move writes the request, then waits for the echo (gPR == rPR, gGTO 1)
  before it reads gOBJ: until the gripper has taken the request, gOBJ still
  describes the previous one (a stale "at position" ends a close at once).
- Every status read checks gFLT; a fault ends a move with
  :class:`GripperFaultError`.
- Widths map through a :class:`Calibration` of the end counts, measured at
  activation when ``auto_calibrate`` is set.
"""

from __future__ import annotations

import threading
import time
from abc import abstractmethod
from typing import Any, Callable, ClassVar, Optional

from pydantic import Field

from omniact_sdk.hal import (
    DeviceConfig, DeviceError, DeviceNotConnectedError, DeviceTimeoutError, Gripper, GripperCommand, GripperConfig, GripperState,
)

from .calibration import Calibration
from .registers import ActionRequest, GripperStatus, ObjectStatus, Status, fault_error
from .transport import RobotiqTransport

__all__ = ["RobotiqGripper", "RobotiqGripperConfig"]

_POLL = 0.005  # s between status reads while waiting (a read is itself ~1 ms on the wire)
_MINOR_FAULTS = (0x05,)  # "action delayed" while an activation finishes: transient


class RobotiqGripperConfig(GripperConfig):
    move_timeout: float = Field(default=5.0, gt=0, description="s for a move or the activation to finish")
    speed: int = Field(default=255, ge=0, le=255, description="finger speed register (0-255)")
    ack_timeout: float = Field(default=1.0, gt=0, description="s for the gripper to echo a request (gPR == rPR)")
    open_count: int = Field(default=0, ge=0, le=255, description="finger position count when fully open")
    closed_count: int = Field(default=255, ge=0, le=255, description="finger position count when fully closed")
    auto_calibrate: bool = Field(default=False, description="measure open_count and closed_count at activation "
                                                            "(the fingers open, close and open: keep them clear)")


class RobotiqGripper(Gripper):
    """A 2F-85 over a transport; subclasses say how to open the link."""

    Config: ClassVar[type[DeviceConfig]] = RobotiqGripperConfig
    config: RobotiqGripperConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        cfg = self.config
        self.calibration = Calibration(cfg.open_count, cfg.closed_count, cfg.max_width)
        self._link: Optional[RobotiqTransport] = None
        self._request = ActionRequest()
        self._stopped = threading.Event()
        self._order = threading.Lock()  # a stop and a move's start never interleave

    @abstractmethod
    def _open_link(self) -> RobotiqTransport:
        """Connect to the gripper (raise DeviceNotConnectedError if unreachable)."""

    @property
    def link(self) -> RobotiqTransport:
        if self._link is None:
            raise DeviceNotConnectedError(f"{self.name}: not connected; call configure() first")
        return self._link

    # -- lifecycle -----------------------------------------------------------
    def _on_configure(self) -> None:
        link = self._open_link()
        try:
            link.read()  # something answers, or configure fails here rather than at the first move
        except BaseException:
            link.close()
            raise
        self._link = link

    def _on_activate(self) -> None:
        status = self.link.read()
        if not (status.act and status.activated) or status.flt:
            self._reset()
            self._send(ActionRequest(act=True, speed=self.config.speed))
            self._wait(lambda s: s.activated, "activation", self.config.move_timeout, faults=False)
        else:
            # already active (a restart of this process): keep the fingers where they are
            self._request = ActionRequest(act=True, gto=status.gto, position=status.echo, speed=self.config.speed)
        if self.config.auto_calibrate:
            self.calibrate()

    def _on_cleanup(self) -> None:
        if self._link is not None:
            self._link.close()
            self._link = None

    def _reset(self) -> None:
        self._send(ActionRequest())  # rACT 0, rATR 0: reset, clears faults
        self._wait(lambda s: s.sta == GripperStatus.RESET and not s.act, "reset", self.config.move_timeout,
                   faults=False)

    # -- registers -------------------------------------------------------------
    def _send(self, request: ActionRequest) -> None:
        self.link.write(request)
        self._request = request

    def _wait(self, done: Callable[[Status], bool], what: str, timeout: float, *, faults: bool = True,
              stoppable: bool = False) -> Status:
        end = time.monotonic() + timeout
        while True:
            status = self.link.read()
            if faults and status.flt and status.flt not in _MINOR_FAULTS:
                raise fault_error(self.name, status.flt)
            if done(status) or (stoppable and self._stopped.is_set()):
                return status
            if time.monotonic() > end:
                raise DeviceTimeoutError(f"{self.name}: {what} not finished after {timeout} s "
                                         f"(status {status})")
            time.sleep(_POLL)

    def _go(self, position: int, force: int, wait: bool) -> Status:
        with self._order:
            self._stopped.clear()
            self._send(ActionRequest(act=True, gto=True, position=position, speed=self.config.speed, force=force))
        # gOBJ is stale until the gripper echoes this request.
        status = self._wait(lambda s: s.gto and s.echo == position, "acknowledging the request",
                            self.config.ack_timeout, stoppable=True)
        if wait and not self._stopped.is_set():
            status = self._wait(lambda s: s.obj != ObjectStatus.MOVING or not s.gto, "the finger move",
                                self.config.move_timeout, stoppable=True)
        return status

    # -- calibration -------------------------------------------------------------
    def calibrate(self) -> Calibration:
        """Measure the end counts: open fully, close fully, open again. The
        fingers must close on nothing (an object would give a wrong end)."""
        opened = self._go(0, 0, wait=True)
        closed = self._go(255, 0, wait=True)
        if closed.obj == ObjectStatus.CONTACT_CLOSING:
            raise DeviceError(f"{self.name}: calibration closed on an object at count {closed.position}; "
                              "clear the fingers and activate again")
        self._go(0, 0, wait=True)
        self.calibration = Calibration(opened.position, closed.position, self.config.max_width)
        return self.calibration

    # -- Gripper -------------------------------------------------------------------
    def _force_count(self, force: float) -> int:
        cfg = self.config
        return max(0, min(255, round((force - cfg.min_force) / (cfg.max_force - cfg.min_force) * 255)))

    def _do_move(self, width: float, force: float, wait: bool) -> GripperCommand:
        cal = self.calibration
        # the end widths ask for the register ends, so the fingers go as far as they can
        target = 0 if width >= self.config.max_width else 255 if width <= 0.0 else cal.count(width)
        grip = self._force_count(force)
        self._go(target, grip, wait)
        cfg = self.config
        # What the registers can express: the calibrated count and 256 steps of force.
        return GripperCommand(width=cal.width(target), force=cfg.min_force + grip / 255.0 * (cfg.max_force - cfg.min_force))

    def _do_stop(self) -> None:
        with self._order:
            self._stopped.set()
            req = self._request
            if self._link is not None and req.act:
                self._send(ActionRequest(act=True, gto=False, position=req.position, speed=req.speed,
                                         force=req.force))

    def _do_state(self) -> GripperState:
        s = self.link.read()
        fresh = s.echo == self._request.position or not self._request.gto
        return GripperState(width=self.calibration.width(s.position), holding=s.holding if fresh else False,
                            moving=bool(s.gto and s.activated and (s.obj == ObjectStatus.MOVING or not fresh)),
                            timestamp=time.monotonic())

    def status(self) -> Status:
        """The raw status registers (gACT..gCU), in any connected state."""
        return self.link.read()
