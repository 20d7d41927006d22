"""Gripper interface: open, close, width, grasp detection."""

from __future__ import annotations

import math
from abc import abstractmethod
from typing import Any, ClassVar, Optional

from pydantic import BaseModel, ConfigDict, Field

from .device import Device, DeviceConfig, SafetyLimitError, command, readable


class GripperConfig(DeviceConfig):
    max_width: float = Field(default=0.085, gt=0, description="m, fully open")
    min_force: float = Field(default=20.0, ge=0, description="N")
    max_force: float = Field(default=235.0, gt=0, description="N")
    default_force: float = Field(default=60.0, gt=0, description="N")


class GripperCommand(BaseModel):
    """A gripper move as sent: width and force after the driver's quantisation."""

    model_config = ConfigDict(frozen=True)

    width: float
    force: float


class GripperState(BaseModel):
    width: float
    holding: Optional[bool] = None  # None: the driver cannot tell
    moving: bool = False
    timestamp: float = 0.0


class Gripper(Device):
    """A parallel gripper. Moves return the :class:`GripperCommand` actually
    sent; read :meth:`get_state` for the width reached and whether it holds."""

    kind: ClassVar[str] = "gripper"
    Config: ClassVar[type[DeviceConfig]] = GripperConfig
    config: GripperConfig

    @property
    def observation_features(self) -> dict[str, Any]:
        return {"width": (1,), "holding": (1,)}

    def _check_force(self, force: Optional[float]) -> float:
        cfg = self.config
        f = cfg.default_force if force is None else float(force)
        if not (math.isfinite(f) and cfg.min_force <= f <= cfg.max_force):
            raise SafetyLimitError(f"{self.name}: force {f} N outside [{cfg.min_force}, {cfg.max_force}] N")
        return f

    @command
    def move_to(self, width: float, *, force: Optional[float] = None, wait: bool = True) -> GripperCommand:
        """Move the fingers to ``width`` metres apart."""
        w = float(width)
        if not (math.isfinite(w) and 0.0 <= w <= self.config.max_width):
            raise SafetyLimitError(f"{self.name}: width {w} m outside [0, {self.config.max_width}] m")
        f = self._check_force(force)
        sent = self._do_move(w, f, wait)
        return sent if sent is not None else GripperCommand(width=w, force=f)

    def open(self, *, wait: bool = True) -> GripperCommand:
        return self.move_to(self.config.max_width, wait=wait)

    def close(self, *, force: Optional[float] = None, wait: bool = True) -> GripperCommand:
        return self.move_to(0.0, force=force, wait=wait)

    def stop(self) -> None:
        self._halt(self._do_stop)

    @readable
    def get_state(self) -> GripperState:
        return self._do_state()

    @abstractmethod
    def _do_move(self, width: float, force: float, wait: bool) -> Optional[GripperCommand]:
        """Start (and with ``wait`` finish) the move; return what was sent if the
        driver changed it (None: as given)."""

    @abstractmethod
    def _do_stop(self) -> None: ...

    @abstractmethod
    def _do_state(self) -> GripperState: ...
