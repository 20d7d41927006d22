"""The two 2F-85 drivers: the same gripper logic over the UR's URCap socket
(``ur5e.robotiq_2f85``) or over the gripper's own Modbus RTU link
(``ur5e.robotiq_2f85_rtu``)."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from omniact_sdk.hal import DeviceConfig

from .gripper import RobotiqGripper, RobotiqGripperConfig
from .transport import RobotiqTransport
from .urcap import URCAP_PORT

__all__ = ["Robotiq2F85", "Robotiq2F85Config", "Robotiq2F85Rtu", "Robotiq2F85RtuConfig"]


class Robotiq2F85Config(RobotiqGripperConfig):
    host: str = Field(description="UR controller address (the URCap serves the socket)")
    port: int = Field(default=URCAP_PORT, ge=1, le=65535)
    timeout: float = Field(default=2.0, gt=0, description="per request, seconds")


class Robotiq2F85(RobotiqGripper):
    """A 2F-85 on a UR arm, through the Robotiq URCap's socket."""

    Config: ClassVar[type[DeviceConfig]] = Robotiq2F85Config
    config: Robotiq2F85Config

    def _open_link(self) -> RobotiqTransport:
        from .urcap import URCapTransport

        return URCapTransport(self.config.host, self.config.port, self.config.timeout)


class Robotiq2F85RtuConfig(RobotiqGripperConfig):
    port: str = Field(description="serial device of the USB-RS485 adapter, e.g. /dev/ttyUSB0 or a "
                                  "/dev/serial/by-id/... link")
    slave: int = Field(default=9, ge=1, le=247, description="Modbus slave id (9 out of the box)")
    baudrate: int = Field(default=115200, gt=0)
    timeout: float = Field(default=0.2, gt=0, description="s to wait for a reply before a retry")
    retries: int = Field(default=2, ge=0, le=10, description="retries of a request with no or a corrupt reply")


class Robotiq2F85Rtu(RobotiqGripper):
    """A 2F-85 on any arm, over Modbus RTU (pyserial, the ``rtu`` extra)."""

    Config: ClassVar[type[DeviceConfig]] = Robotiq2F85RtuConfig
    config: Robotiq2F85RtuConfig

    def _open_link(self) -> RobotiqTransport:
        from .rtu import RtuTransport

        cfg = self.config
        return RtuTransport(cfg.port, slave=cfg.slave, baudrate=cfg.baudrate, timeout=cfg.timeout,
                            retries=cfg.retries)
