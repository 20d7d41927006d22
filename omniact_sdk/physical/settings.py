"""``[settings.skills]``: which devices the physical skills use and which
strategy runs each skill. Every key is optional::

    [settings.skills]
    arm = "arm"                  # '' = the first Arm among the devices
    gripper = ""                 # '' = the first Gripper
    base = ""                    # '' = the first MobileBase
    cameras = ["front"]          # [] = every active Camera
    pick_and_place = ""          # a strategy name; '' = the first that drives these devices
    navigate_to = ""
    get_observation = ""
    detector = "color"           # for the strategies that need one; '' = none configured
    detector_options = { colors = { cup = [200, 30, 30] } }
"""

from __future__ import annotations

from typing import Any, Optional, TypeVar

from pydantic import BaseModel, ConfigDict, Field

from ..config import section
from ..skills import SkillContext

__all__ = ["PhysicalSettings", "physical_settings", "pick_device"]

D = TypeVar("D")


class PhysicalSettings(BaseModel):
    model_config = ConfigDict(extra="forbid")

    arm: str = ""
    gripper: str = ""
    base: str = ""
    cameras: list[str] = Field(default_factory=list)
    pick_and_place: str = Field(default="", description="grasp strategy name ('' = the first that accepts)")
    navigate_to: str = Field(default="", description="navigation strategy name")
    get_observation: str = Field(default="", description="observation strategy name")
    detector: str = Field(default="", description="detector name for the strategies that need one")
    detector_options: dict[str, Any] = Field(default_factory=dict)
    frames_dir: Optional[str] = Field(default=None, description="if set, get_observation writes its frames here")


def physical_settings(ctx: SkillContext) -> PhysicalSettings:
    return section(ctx.settings, "skills", PhysicalSettings)


def pick_device(ctx: SkillContext, kind: type[D], name: str, what: str) -> D:
    """The device called ``name`` (checked to be a ``kind``), or the first
    ``kind`` among the deployment's devices; LookupError names what to add."""
    if name:
        return ctx.device(name, kind)
    found = ctx.devices_of(kind)
    if not found:
        raise LookupError(f"no {what} among the deployment's devices (add a [devices.NAME] table with a "
                          f"{what} driver, e.g. {_EXAMPLES.get(what, 'sim_mujoco.' + what)})")
    return next(iter(found.values()))


_EXAMPLES = {"arm": "sim_mujoco.arm or ur5e.arm", "gripper": "sim_mujoco.gripper or ur5e.robotiq_2f85",
             "base": "sim_mujoco.base or keenon.base", "camera": "sim_mujoco.camera"}
