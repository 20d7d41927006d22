"""Visual monitors (paper §3.3 and appendix "Visual Monitor"): one contract,
three tiers registered through ``omniact_register_monitors``:

``fast``     OpenCV pixel tier (:class:`~omniact_sdk.monitors.fast.FastMonitor`)
``depth``    3-D change in the target from depth cameras (:class:`~omniact_sdk.monitors.depth.DepthMonitor`)
``learned``  a tiny CNN, torch extra (:class:`~omniact_sdk.monitors.learned.LearnedMonitor`)
``vlm``      an OpenAI-compatible vision model (:class:`~omniact_sdk.monitors.vlm.VLMMonitor`)
``cascade``  fast watches; checks by cost, depth, fast, learned, VLM (:class:`~omniact_sdk.monitors.cascade.CascadeMonitor`)

Names resolve lazily: importing this package imports neither numpy nor OpenCV.
"""

from __future__ import annotations

from .._lazy import lazy_attributes


_LAZY = {
    "Anomaly": "omniact_sdk.monitors.base",
    "FrameSet": "omniact_sdk.monitors.base",
    "Monitor": "omniact_sdk.monitors.base",
    "MonitorError": "omniact_sdk.monitors.base",
    "Verification": "omniact_sdk.monitors.base",
    "WatchSession": "omniact_sdk.monitors.base",
    "WatchTask": "omniact_sdk.monitors.base",
    "Verdict": "omniact_sdk.monitors.verdict",
    "VerdictParseError": "omniact_sdk.monitors.verdict",
    "parse_verdict": "omniact_sdk.monitors.verdict",
    "SceneCalibration": "omniact_sdk.monitors.calibration",
    "FastMonitor": "omniact_sdk.monitors.fast",
    "VLMMonitor": "omniact_sdk.monitors.vlm",
    "CascadeMonitor": "omniact_sdk.monitors.cascade",
    "DepthMonitor": "omniact_sdk.monitors.depth",
    "LearnedMonitor": "omniact_sdk.monitors.learned",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
