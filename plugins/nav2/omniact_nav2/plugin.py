"""omniact entry point ``nav2``: driver ``nav2.base``. No I/O and no roslibpy at import."""

from __future__ import annotations

from typing import Callable

from omniact_sdk.plugins import hookimpl


@hookimpl
def omniact_register_drivers(register: Callable[..., None]) -> None:
    register("nav2.base", "omniact_nav2.base:Nav2Base")  # imported when a deployment uses it
