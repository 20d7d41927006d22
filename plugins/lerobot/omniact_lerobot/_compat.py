"""Import lerobot (and torch) on demand, the CPU way.

torchvision 0.28 from PyPI links CUDA libraries; beside the CPU torch its C++
ops do not load and ``import torchvision`` fails with "operator
torchvision::nms does not exist" when registering the fake kernels. Defining
the two op schemas first lets it import (:mod:`.torchvision_ops`, which setup
also hooks into every interpreter); ACT and Diffusion never call them.

lerobot 0.4.4 was written against transformers 4; with transformers 5 (which
this environment's other packages need) ``lerobot.policies`` fails to import
because its package ``__init__`` imports GR00T's model code. Its config module
alone imports fine, so the groot package is registered without running its
``__init__``: every other policy, ACT included, is untouched; GR00T is not
usable here.
"""

from __future__ import annotations

import os
import threading
from types import ModuleType

from omniact_sdk.errors import MissingExtraError

__all__ = ["DISTRIBUTION", "lerobot_available", "require_lerobot"]

DISTRIBUTION = "omniact-lerobot"
_lock = threading.Lock()
_ready = False


def _transformers_major() -> int:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return int(version("transformers").split(".")[0])
    except (PackageNotFoundError, ValueError):
        return 0


def _skip_groot_init(lerobot: ModuleType) -> None:
    import sys
    from pathlib import Path

    name = "lerobot.policies.groot"
    if name in sys.modules or "lerobot.policies" in sys.modules or _transformers_major() < 5:
        return
    pkg = ModuleType(name)
    pkg.__path__ = [str(Path(lerobot.__file__).parent / "policies" / "groot")]
    pkg.__package__ = name
    sys.modules[name] = pkg


def require_lerobot() -> ModuleType:
    """The ``lerobot`` package, ready to use offline on the CPU; MissingExtraError
    names the extra when torch or lerobot is not installed."""
    global _ready
    with _lock:
        # No weights or datasets can be fetched: fail fast instead of retrying the Hub.
        os.environ.setdefault("HF_HUB_OFFLINE", "1")
        try:
            import torch
        except ImportError as exc:
            raise MissingExtraError("torch", DISTRIBUTION, "lerobot") from exc
        if not _ready:
            from .torchvision_ops import define_torchvision_ops

            define_torchvision_ops()
        try:
            import lerobot

            _skip_groot_init(lerobot)
            import lerobot.datasets.lerobot_dataset  # noqa: F401 - the piece every path needs
        except ImportError as exc:
            raise MissingExtraError("lerobot", DISTRIBUTION, "lerobot") from exc
        if not _ready:
            from .backbone import register

            register()
        _ready = True
        return lerobot


def lerobot_available() -> bool:
    try:
        require_lerobot()
    except MissingExtraError:
        return False
    return True
