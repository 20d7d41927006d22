"""omniact entry point ``ur5e``: drivers ``ur5e.arm`` and ``ur5e.robotiq_2f85``.

Importing this module imports neither ur_rtde nor opens a socket."""

from __future__ import annotations

from typing import Callable

from omniact_sdk.plugins import hookimpl


@hookimpl
def omniact_register_drivers(register: Callable[..., None]) -> None:
    from .arm import UR5eArm
    from .robotiq import Robotiq2F85

    register("ur5e.arm", UR5eArm)
    register("ur5e.robotiq_2f85", Robotiq2F85)
