"""Hardware abstraction layer: device lifecycle and the Arm, Gripper,
MobileBase and Camera interfaces. Safety limits are enforced here, before a
command reaches a driver, so no planner output is trusted with them."""

from .arm import Arm, ArmConfig, ArmLimits, ArmState, JointCommand, LinearCommand
from .camera import Camera, CameraConfig, Frame
from .device import (
    Device,
    DeviceConfig,
    DeviceError,
    DeviceFaultError,
    DeviceNotConnectedError,
    DeviceStateError,
    DeviceTimeoutError,
    LifecycleState,
    SafetyLimitError,
    command,
    readable,
)
from .geometry import Box, Pose, Pose2D
from .gripper import Gripper, GripperCommand, GripperConfig, GripperState
from .mobile_base import BaseState, MobileBase, MobileBaseConfig, NavFault, NavStatus

__all__ = [
    "Arm", "ArmConfig", "ArmLimits", "ArmState",
    "BaseState", "Box",
    "Camera", "CameraConfig",
    "Device", "DeviceConfig", "DeviceError", "DeviceFaultError", "DeviceNotConnectedError", "DeviceStateError",
    "DeviceTimeoutError",
    "Frame",
    "Gripper", "GripperCommand", "GripperConfig", "GripperState",
    "JointCommand", "LinearCommand",
    "LifecycleState",
    "MobileBase", "MobileBaseConfig",
    "NavFault", "NavStatus",
    "Pose", "Pose2D",
    "SafetyLimitError",
    "command", "readable",
]
