"""Robotiq 2F-85 drivers: one gripper logic (:mod:`.gripper`) over the
register model (:mod:`.registers`), with two transports, the UR's URCap
socket (:mod:`.urcap`) and Modbus RTU over a serial port (:mod:`.rtu`).
:mod:`.peer` is a Modbus RTU stand-in for the gripper on a pseudo-terminal.

Importing this package opens nothing and does not import pyserial."""

from .calibration import Calibration
from .drivers import Robotiq2F85, Robotiq2F85Config, Robotiq2F85Rtu, Robotiq2F85RtuConfig
from .gripper import RobotiqGripper, RobotiqGripperConfig
from .registers import ActionRequest, GripperFaultError, GripperStatus, ObjectStatus, Status
from .urcap import URCAP_PORT

__all__ = [
    "ActionRequest", "Calibration", "GripperFaultError", "GripperStatus", "ObjectStatus", "Robotiq2F85",
    "Robotiq2F85Config", "Robotiq2F85Rtu", "Robotiq2F85RtuConfig", "RobotiqGripper", "RobotiqGripperConfig",
    "Status", "URCAP_PORT",
]
