"""omniact entry point ``keenon``: driver ``keenon.base``. No I/O at import."""

from __future__ import annotations

from typing import Callable

from omniact_sdk.plugins import hookimpl


@hookimpl
def omniact_register_drivers(register: Callable[..., None]) -> None:
    register("keenon.base", "omniact_keenon.base:KeenonBase")  # imported when a deployment uses it
