"""What each RTDE output variable reads from the emulated controller."""

from __future__ import annotations

import time
from typing import Any, Callable

from . import rtde_types
from .controller import Controller


def reader(ctrl: Controller) -> Callable[[str], Any]:
    def read(name: str) -> Any:
        c = ctrl
        if name in ("actual_q", "target_q"):
            return tuple(c.q)
        if name in ("actual_qd", "target_qd"):
            return tuple(c.qd)
        if name in ("actual_TCP_pose", "target_TCP_pose"):
            return tuple(c.tcp_pose())
        if name == "timestamp":
            return time.monotonic() - c.started
        if name == "robot_mode":
            return c.robot_mode
        if name == "safety_mode" or name == "safety_status":
            return c.safety_mode
        if name == "robot_status_bits":
            return c.robot_status_bits()
        if name == "safety_status_bits":
            return c.safety_status_bits()
        if name == "runtime_state":
            return c.runtime_state()
        if name == "speed_scaling" or name == "target_speed_fraction":
            return c.speed_slider
        if name == "payload":
            return c.payload
        if name == "payload_cog":
            return c.payload_cog
        if name == "joint_mode":
            return (255 if c.robot_mode == 7 else 253,) * 6
        if name.startswith("output_int_register_"):
            return c.out_int[int(name.rsplit("_", 1)[1])]
        if name.startswith("output_double_register_"):
            return c.out_double[int(name.rsplit("_", 1)[1])]
        if name.startswith("input_int_register_"):
            return c.in_int[int(name.rsplit("_", 1)[1])]
        if name.startswith("input_double_register_"):
            return c.in_double[int(name.rsplit("_", 1)[1])]
        if name == "joint_temperatures":
            return (35.0,) * 6
        if name == "actual_main_voltage":
            return 48.0
        if name == "actual_robot_voltage":
            return 48.0 if c.robot_mode >= 4 else 0.0
        kind = rtde_types.type_of(name) or "DOUBLE"
        if kind.startswith("VECTOR"):
            n = int(rtde_types.FORMATS[kind][0])
            return (0.0 if kind.endswith("D") else 0,) * n
        return 0.0 if kind == "DOUBLE" else (False if kind == "BOOL" else 0)

    return read
