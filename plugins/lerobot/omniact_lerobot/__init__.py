"""OmniAct and LeRobot (the ``lerobot`` extra): a recorder that turns the
scripted expert's sim episodes into a ``LeRobotDataset``, a small CPU trainer
for an ACT policy, the ``lerobot`` strategy that runs such a checkpoint as
``pick_and_place``, and adapters both ways between LeRobot's ``Robot`` API and
the HAL. Importing this package imports neither torch nor lerobot."""

from __future__ import annotations

__all__: list[str] = []
