"""OmniAct for lerobot's command-line tools: importing this registers robot type
``omniact`` (the simulated tabletop, or any OmniAct arm, as a ``lerobot.robots.Robot``)
and env type ``omniact`` (the tabletop as a gymnasium env for ``lerobot-eval``).

lerobot finds it by its distribution name (``lerobot_robot_*``); the code lives in
``omniact_lerobot`` (:mod:`omniact_lerobot.lerobot_plugin`)."""

from omniact_lerobot.lerobot_plugin import register

OmniActRobotConfig, OmniActRobot, OmniActEnvConfig = register()

__all__ = ["OmniActEnvConfig", "OmniActRobot", "OmniActRobotConfig"]
