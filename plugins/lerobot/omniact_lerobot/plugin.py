"""Entry point of the ``omniact`` group: the ``omniact lerobot`` command, the
``lerobot`` pick_and_place strategy and the ``lerobot.arm`` / ``lerobot.gripper``
drivers (over any LeRobot robot). Importing this module imports neither torch nor lerobot."""

from __future__ import annotations

from typing import Any

from omniact_sdk.plugins import hookimpl


@hookimpl
def omniact_register_commands(register: Any) -> None:
    register("lerobot", "omniact_lerobot.commands.lerobot")


@hookimpl
def omniact_register_skill_strategies(register: Any) -> None:
    from .strategy import LeRobotGrasp

    register(LeRobotGrasp())


@hookimpl
def omniact_register_drivers(register: Any) -> None:
    register("lerobot.arm", "omniact_lerobot.drivers:LeRobotArm")
    register("lerobot.gripper", "omniact_lerobot.drivers:LeRobotGripper")
