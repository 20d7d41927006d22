"""RTDE variable names and their wire types, after ur_rtde's ``robot_state``
table and Universal Robots' RTDE guide (big-endian; the type names are the
ones the controller returns in its recipe answers)."""

from __future__ import annotations

import re
import struct
from typing import Any, Optional, Sequence

# type name -> struct format (without the '>' prefix)
FORMATS: dict[str, str] = {
    "BOOL": "?", "UINT8": "B", "UINT32": "I", "UINT64": "Q", "INT32": "i", "DOUBLE": "d",
    "VECTOR3D": "3d", "VECTOR6D": "6d", "VECTOR6INT32": "6i", "VECTOR6UINT32": "6I",
}

_V6 = ("target_q target_qd target_qdd target_current target_moment actual_q actual_qd actual_current "
       "joint_control_output actual_TCP_pose actual_TCP_speed actual_TCP_force target_TCP_pose target_TCP_speed "
       "joint_temperatures actual_joint_voltage ft_raw_wrench actual_current_window target_current_window "
       "actual_current_as_torque joint_position_deviation_ratio external_force_torque elbow_position "
       "elbow_velocity target_q_input").split()
_DOUBLE = ("timestamp actual_execution_time speed_scaling target_speed_fraction actual_momentum actual_main_voltage "
           "actual_robot_voltage actual_robot_current standard_analog_input0 standard_analog_input1 "
           "standard_analog_output0 standard_analog_output1 io_current tool_analog_input0 tool_analog_input1 "
           "tool_output_current tool_temperature tcp_force_scalar payload speed_slider_fraction "
           "standard_analog_output_0 standard_analog_output_1 collision_detection_ratio "
           "euromap67_24V_voltage euromap67_24V_current").split()
_UINT32 = ("runtime_state robot_status_bits safety_status_bits analog_io_types tool_mode tool_analog_input_types "
           "output_bit_registers0_to_31 output_bit_registers32_to_63 input_bit_registers0_to_31 "
           "input_bit_registers32_to_63 speed_slider_mask script_control_line time_scale_source "
           "euromap67_input_bits euromap67_output_bits").split()
_INT32 = "robot_mode safety_mode safety_status tool_output_voltage".split()
_UINT64 = "actual_digital_input_bits actual_digital_output_bits actual_configurable_digital_io_bits".split()
_UINT8 = ("standard_digital_output_mask standard_digital_output configurable_digital_output_mask "
          "configurable_digital_output tool_digital_output_mask tool_digital_output standard_analog_output_mask "
          "standard_analog_output_type tool_output_mode tool_digital_output0_mode tool_digital_output1_mode").split()
_V3 = "actual_tool_accelerometer payload_cog payload_inertia".split()

TYPES: dict[str, str] = {}
for names, kind in ((_V6, "VECTOR6D"), (_DOUBLE, "DOUBLE"), (_UINT32, "UINT32"), (_INT32, "INT32"),
                    (_UINT64, "UINT64"), (_UINT8, "UINT8"), (_V3, "VECTOR3D")):
    TYPES.update(dict.fromkeys(names, kind))
TYPES["joint_mode"] = "VECTOR6INT32"

_REGISTER = re.compile(r"^(input|output)_(int|double|bit)_register_(\d+)$")


def type_of(name: str) -> Optional[str]:
    """The wire type of ``name``, or None when the controller does not know it
    (it then answers ``NOT_FOUND``)."""
    m = _REGISTER.match(name)
    if m:
        index = int(m.group(3))
        kind = m.group(2)
        if kind == "bit":
            return "BOOL" if 64 <= index <= 127 else None
        return ("INT32" if kind == "int" else "DOUBLE") if index <= 47 else None
    return TYPES.get(name)


def pack(types: Sequence[str], values: Sequence[Any]) -> bytes:
    fmt = ">" + "".join(FORMATS[t] for t in types)
    flat: list[Any] = []
    for t, v in zip(types, values):
        if t.startswith("VECTOR"):
            flat.extend(v)
        else:
            flat.append(v)
    return struct.pack(fmt, *flat)


def unpack(types: Sequence[str], payload: bytes) -> list[Any]:
    fmt = ">" + "".join(FORMATS[t] for t in types)
    flat = list(struct.unpack(fmt, payload[:struct.calcsize(fmt)]))
    out: list[Any] = []
    for t in types:
        n = int(FORMATS[t][0]) if FORMATS[t][0].isdigit() else 1
        out.append(tuple(flat[:n]) if n > 1 else flat[0])
        del flat[:n]
    return out
