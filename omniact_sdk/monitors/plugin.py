"""Built-in plugin ``core.monitors``: registers the monitor tiers.

``fast(calibration=..., **thresholds)``, ``depth(calibration=...)``,
``learned(calibration=..., checkpoint=None)``, ``vlm(base_url=..., model=..., ...)``
and ``cascade(fast={...}, depth={}, learned={}, vlm={...}, confirm="always")``. Importing this module
imports neither numpy nor OpenCV.
"""

from __future__ import annotations

from typing import Any, Callable

from ..plugins import hookimpl


def fast(calibration: Any = None, **options: Any) -> Any:
    from .fast import FastMonitor

    return FastMonitor(calibration, **options)


def vlm(**options: Any) -> Any:
    from .vlm import VLMMonitor

    return VLMMonitor(**options)


def depth(calibration: Any = None, **options: Any) -> Any:
    from .depth import DepthMonitor

    return DepthMonitor(calibration, **options)


def learned(calibration: Any = None, **options: Any) -> Any:
    """Needs the ``monitor-learned`` extra (torch); the error names it."""
    from .learned import LearnedMonitor

    return LearnedMonitor(calibration, **options)


def cascade(calibration: Any = None, **options: Any) -> Any:
    """``calibration`` (e.g. the one a plugin provides) goes to the pixel tier unless ``fast`` has its own."""
    from .cascade import CascadeMonitor

    if calibration is not None:
        options["fast"] = {"calibration": calibration, **dict(options.get("fast") or {})}
    return CascadeMonitor.from_options(**options)


@hookimpl
def omniact_register_monitors(register: Callable[[str, Callable[..., Any]], None]) -> None:
    register("fast", fast)
    register("vlm", vlm)
    register("depth", depth)
    register("learned", learned)
    register("cascade", cascade)
