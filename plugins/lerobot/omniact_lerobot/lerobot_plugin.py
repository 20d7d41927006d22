"""What lerobot's own command-line tools need from this package.

``lerobot-record``, ``lerobot-eval`` (and ``lerobot-replay``, ``-calibrate``,
...) call ``register_third_party_plugins()`` before they parse their
arguments: it imports every installed distribution whose *name* starts with
``lerobot_robot_`` (or ``_camera_``, ``_teleoperator_``, ``_policy_``). That
is why a second, tiny distribution ``lerobot_robot_omniact``
(``plugins/lerobot_robot_omniact``) exists: importing it calls :func:`register`.
Without it installed, ``--robot.discover_packages_path=lerobot_robot_omniact``
(lerobot's other plugin hook, read by its argument parser) does the same.
"""

from __future__ import annotations

from typing import Any

__all__ = ["register"]


def register() -> tuple[Any, Any, Any]:
    """Register robot type ``omniact``, env type ``omniact`` (and its gymnasium id) and the
    small ACT backbone the bundled checkpoints use; returns
    ``(OmniActRobotConfig, OmniActRobot, OmniActEnvConfig)``."""
    from ._compat import require_lerobot

    require_lerobot()  # also registers the backbone with torchvision.models
    from .robot import robot_classes
    from .sim_env import OmniActEnvConfig, register_gym_env

    config_cls, robot_cls = robot_classes()
    register_gym_env()
    return config_cls, robot_cls, OmniActEnvConfig
