"""The Robotiq 2F-85 register model (instruction manual, "Control" section),
shared by every transport.

Action request, 3 registers from 0x03E8 (6 bytes, high byte first):
byte 0 ``rACT`` bit 0, ``rGTO`` bit 3, ``rATR`` bit 4, ``rARD`` bit 5;
bytes 1-2 reserved; byte 3 ``rPR`` (position request); byte 4 ``rSP`` (speed);
byte 5 ``rFR`` (force).

Status, 3 input registers from 0x07D0: byte 0 ``gACT`` bit 0, ``gGTO`` bit 3,
``gSTA`` bits 4-5, ``gOBJ`` bits 6-7; byte 1 reserved; byte 2 ``gFLT`` (low
nibble; the controller's ``kFLT`` in the high nibble); byte 3 ``gPR`` (echo of
``rPR``); byte 4 ``gPO`` (finger position); byte 5 ``gCU`` (current, x 10 mA).
Positions: 0 is open, 255 is closed (a 2F-85 stops short of 255).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from omniact_sdk.hal import DeviceFaultError

__all__ = [
    "ACTION_REGISTER", "ActionRequest", "FAULTS", "GripperFaultError", "GripperStatus", "ObjectStatus",
    "STATUS_REGISTER", "Status", "fault_error",
]

ACTION_REGISTER = 0x03E8
STATUS_REGISTER = 0x07D0
REGISTER_COUNT = 3


class GripperStatus(IntEnum):
    """gSTA."""

    RESET = 0
    ACTIVATING = 1
    ACTIVE = 3


class ObjectStatus(IntEnum):
    """gOBJ; valid only while gGTO = 1."""

    MOVING = 0
    CONTACT_OPENING = 1
    CONTACT_CLOSING = 2
    AT_POSITION = 3


#: gFLT codes (manual, "Gripper status", fault status register).
FAULTS: dict[int, str] = {
    0x05: "action delayed: the activation (re-activation) must finish first",
    0x07: "the activation bit must be set before an action",
    0x08: "maximum operating temperature exceeded (>= 85 C); let it cool below 80 C",
    0x09: "no communication for at least 1 second",
    0x0A: "under minimum operating voltage",
    0x0B: "automatic release in progress",
    0x0C: "internal fault; contact Robotiq support",
    0x0D: "activation fault: check that nothing blocks the fingers",
    0x0E: "overcurrent triggered",
    0x0F: "automatic release completed",
}
#: Faults that only a reset (rACT 0, then 1) clears; below 0x08 they are minor.
MAJOR_FAULTS = frozenset(range(0x0A, 0x10))


class GripperFaultError(DeviceFaultError, RuntimeError):
    """The gripper reported a fault (gFLT); ``code`` is the raw value."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


def fault_error(name: str, code: int) -> GripperFaultError:
    what = FAULTS.get(code, "unknown fault code")
    fix = "; deactivate and activate again to reset it" if code in MAJOR_FAULTS else ""
    return GripperFaultError(f"{name}: gripper fault 0x{code:02X}: {what}{fix}", code)


def _byte(name: str, value: int) -> int:
    if not 0 <= value <= 255:
        raise ValueError(f"{name} must be 0-255, got {value}")
    return value


@dataclass(frozen=True)
class ActionRequest:
    act: bool = False
    gto: bool = False
    atr: bool = False
    ard: bool = False
    position: int = 0
    speed: int = 255
    force: int = 0

    def to_bytes(self) -> bytes:
        flags = int(self.act) | int(self.gto) << 3 | int(self.atr) << 4 | int(self.ard) << 5
        return bytes((flags, 0, 0, _byte("rPR", self.position), _byte("rSP", self.speed), _byte("rFR", self.force)))

    @classmethod
    def from_bytes(cls, data: bytes) -> "ActionRequest":
        if len(data) != 6:
            raise ValueError(f"an action request is 6 bytes, got {len(data)}")
        f = data[0]
        return cls(act=bool(f & 1), gto=bool(f >> 3 & 1), atr=bool(f >> 4 & 1), ard=bool(f >> 5 & 1),
                   position=data[3], speed=data[4], force=data[5])


@dataclass(frozen=True)
class Status:
    act: bool = False
    gto: bool = False
    sta: int = GripperStatus.RESET
    obj: int = ObjectStatus.MOVING
    flt: int = 0
    kflt: int = 0
    echo: int = 0  # gPR
    position: int = 0  # gPO
    current: int = 0  # gCU, x 10 mA

    @property
    def activated(self) -> bool:
        return self.sta == GripperStatus.ACTIVE

    @property
    def holding(self) -> bool:
        return self.gto and self.obj in (ObjectStatus.CONTACT_OPENING, ObjectStatus.CONTACT_CLOSING)

    def to_bytes(self) -> bytes:
        b0 = int(self.act) | int(self.gto) << 3 | (self.sta & 3) << 4 | (self.obj & 3) << 6
        return bytes((b0, 0, (self.kflt & 0xF) << 4 | (self.flt & 0xF), _byte("gPR", self.echo),
                      _byte("gPO", self.position), _byte("gCU", self.current)))

    @classmethod
    def from_bytes(cls, data: bytes) -> "Status":
        if len(data) != 6:
            raise ValueError(f"a status is 6 bytes, got {len(data)}")
        b0 = data[0]
        return cls(act=bool(b0 & 1), gto=bool(b0 >> 3 & 1), sta=b0 >> 4 & 3, obj=b0 >> 6 & 3, flt=data[2] & 0xF,
                   kflt=data[2] >> 4, echo=data[3], position=data[4], current=data[5])
