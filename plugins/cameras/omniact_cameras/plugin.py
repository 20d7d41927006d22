"""The ``cameras`` entry point: drivers ``cameras.uvc``, ``cameras.stream``
and ``cameras.realsense``, the ``omniact calibrate`` command, and the monitor
calibration of a deployment's calibrated cameras (``[settings.cameras]``).
Importing it imports neither OpenCV nor PyAV and opens nothing."""

from __future__ import annotations

from typing import Any, Mapping, Optional

from omniact_sdk.plugins import hookimpl


@hookimpl
def omniact_register_drivers(register: Any) -> None:
    register("cameras.uvc", "omniact_cameras.uvc:UvcCamera")
    register("cameras.stream", "omniact_cameras.stream:StreamCamera")
    register("cameras.realsense", "omniact_cameras.realsense:RealSenseCamera")


@hookimpl
def omniact_register_commands(register: Any) -> None:
    register("calibrate", "omniact_cameras.commands.calibrate")


@hookimpl
def omniact_monitor_calibration(runtime: Any) -> Optional[Mapping[str, Any]]:
    """Regions of the places in each calibrated camera, and the object colours."""
    if not runtime.settings.get("cameras"):
        return None
    from .scene import monitor_calibration

    return monitor_calibration(runtime)
