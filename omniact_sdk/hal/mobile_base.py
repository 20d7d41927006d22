"""Mobile base interface: named places, go-to, cancel, status."""

from __future__ import annotations

import time
from abc import abstractmethod
from enum import Enum
from typing import Any, ClassVar, Optional

from pydantic import BaseModel, Field, model_validator

from .device import Device, DeviceConfig, DeviceTimeoutError, SafetyLimitError, command, readable
from .geometry import Pose2D


class MobileBaseConfig(DeviceConfig):
    locations: dict[str, Pose2D] = Field(default_factory=dict, description="named places on the map")
    allowed_locations: Optional[list[str]] = Field(
        default=None, description="places the base may be sent to; None: all named places"
    )
    max_speed: float = Field(default=0.6, gt=0, description="m/s")

    @model_validator(mode="after")
    def _allowed_known(self) -> "MobileBaseConfig":
        unknown = sorted(set(self.allowed_locations or ()) - set(self.locations))
        if unknown:
            raise ValueError(f"allowed_locations names places not in locations: {', '.join(unknown)}")
        return self


class NavStatus(str, Enum):
    IDLE = "idle"
    MOVING = "moving"
    ARRIVED = "arrived"
    CANCELLED = "cancelled"
    BLOCKED = "blocked"
    FAILED = "failed"

    @property
    def done(self) -> bool:
        return self is not NavStatus.MOVING


class NavFault(str, Enum):
    """Why a goal ended or was refused, beyond the plain status; each maps to
    one result code in ``omniact_sdk.physical.navigate_to.FAULT_CODES``."""

    ESTOP = "estop"  # emergency stop latched
    LOCALIZATION_LOST = "localization_lost"  # the robot does not know where it is
    CHARGING = "charging"  # locked in charge mode on the dock
    BATTERY_LOW = "battery_low"  # below the configured minimum
    REJECTED = "rejected"  # the navigation stack refused the goal
    PREEMPTED = "preempted"  # someone else's goal or cancel replaced ours
    ABORTED = "aborted"  # the navigation stack gave up (no path, recoveries exhausted)
    MISMATCH = "mismatch"  # a result that is not for this goal or this place
    LINK_LOST = "link_lost"  # the connection to the robot dropped mid-goal


class BaseState(BaseModel):
    status: NavStatus
    pose: Pose2D
    location: Optional[str] = None  # the named place the base is at, if any
    target: Optional[str] = None
    message: str = ""
    timestamp: float = 0.0
    goal_id: Optional[str] = None  # the driver's id of the goal this state belongs to
    fault: Optional[NavFault] = None
    distance_remaining: Optional[float] = None  # m along the planned path, when the robot reports it
    battery: Optional[float] = None  # state of charge, 0..1, when known
    localized: Optional[bool] = None


class MobileBase(Device):
    kind: ClassVar[str] = "mobile_base"
    Config: ClassVar[type[DeviceConfig]] = MobileBaseConfig
    config: MobileBaseConfig

    @property
    def observation_features(self) -> dict[str, Any]:
        return {"pose": (3,), "locations": tuple(self.allowed_locations())}

    def allowed_locations(self) -> list[str]:
        cfg = self.config
        return sorted(cfg.allowed_locations if cfg.allowed_locations is not None else cfg.locations)

    def resolve(self, location: str) -> tuple[str, Pose2D]:
        """The canonical name and pose of an allowed place (LookupError if unknown,
        SafetyLimitError if not allowed). Matching ignores case and spaces."""
        key = location.strip().lower().replace(" ", "_")
        names = {n.lower(): n for n in self.config.locations}
        if key not in names:
            raise LookupError(f"{self.name}: unknown place {location!r}; known: {', '.join(self.allowed_locations())}")
        name = names[key]
        if name not in self.allowed_locations():
            raise SafetyLimitError(f"{self.name}: place {name!r} is not in allowed_locations")
        return name, self.config.locations[name]

    @command
    def go_to(self, location: str, *, wait: bool = True, timeout: Optional[float] = None) -> BaseState:
        """Drive to a named place. With ``wait`` it returns the final state."""
        name, pose = self.resolve(location)
        self._do_go_to(name, pose)
        if not wait:
            return self._do_status()
        return self.wait(timeout)

    @readable
    def wait(self, timeout: Optional[float] = None) -> BaseState:
        end = None if timeout is None else time.monotonic() + timeout
        while True:
            st = self._do_status()
            if st.status.done:
                return st
            if end is not None and time.monotonic() > end:
                raise DeviceTimeoutError(f"{self.name}: not arrived after {timeout:.1f} s")
            time.sleep(0.005)

    def cancel(self) -> None:
        """Stop the current goal. Allowed in every state."""
        self._halt(self._do_cancel)

    stop = cancel

    @readable
    def status(self) -> BaseState:
        return self._do_status()

    def _do_stop(self) -> None:
        self._do_cancel()

    @abstractmethod
    def _do_go_to(self, name: str, pose: Pose2D) -> None:
        """Start driving; return at once."""

    @abstractmethod
    def _do_cancel(self) -> None: ...

    @abstractmethod
    def _do_status(self) -> BaseState: ...
