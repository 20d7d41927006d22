"""omniact entry point ``ur5e``: drivers ``ur5e.arm``, ``ur5e.robotiq_2f85``
(URCap socket) and ``ur5e.robotiq_2f85_rtu`` (Modbus RTU).

Importing this module imports neither ur_rtde nor pyserial, and opens nothing."""

from __future__ import annotations

from typing import Callable

from omniact_sdk.plugins import hookimpl


@hookimpl
def omniact_register_drivers(register: Callable[..., None]) -> None:
    # imported when a deployment uses them
    register("ur5e.arm", "omniact_ur5e.arm:UR5eArm")
    register("ur5e.robotiq_2f85", "omniact_ur5e.robotiq:Robotiq2F85")
    register("ur5e.robotiq_2f85_rtu", "omniact_ur5e.robotiq:Robotiq2F85Rtu")
    register("ur5e.robotiq_2f85_rtu_peer", "omniact_ur5e.robotiq.peer_device:Robotiq2F85RtuPeer")
