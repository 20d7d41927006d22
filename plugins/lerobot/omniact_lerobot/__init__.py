"""OmniAct and LeRobot (the ``lerobot`` extra): a recorder that turns the
scripted expert's sim episodes into a ``LeRobotDataset``, a small CPU trainer
for an ACT policy, the ``lerobot`` strategy that runs such a checkpoint as
``pick_and_place``, and adapters both ways between LeRobot's ``Robot`` API and
the HAL. Importing this package imports neither torch nor lerobot:
``OmniActRobot`` and ``OmniActRobotConfig`` are made on first access (where
lerobot's ``make_robot_from_config`` looks for them)."""

from __future__ import annotations

__all__ = ["OmniActRobot", "OmniActRobotConfig"]


def __getattr__(name: str) -> object:  # no typing import: a .pth line imports this package at start-up
    if name in ("OmniActRobot", "OmniActRobotConfig"):
        from .robot import robot_classes

        config_cls, robot_cls = robot_classes()
        return robot_cls if name == "OmniActRobot" else config_cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
