"""``pick_and_place`` over any Arm + Gripper; the strategy does the moving."""

from __future__ import annotations

from pydantic import Field

from ..actions import ActionType, Domain, ResultCode, SkillResult
from ..hal import Arm, Gripper
from ..skills import Skill, SkillContext, SkillParams
from .settings import physical_settings, pick_device
from .strategies import GraspStrategy, strategy_book

__all__ = ["PickAndPlace", "PickAndPlaceParams"]


class PickAndPlaceParams(SkillParams):
    # The arm reaches the desk's containers only: a planner must not send it to the sofa.
    item_name: str = Field(min_length=1, description="object to move (name or class, e.g. pillbox, bowl, water)",
                           json_schema_extra={"vocabulary": ["objects"]})
    source: str = Field(default="", description="where it is now: tray, basket or table ('' = wherever it is)",
                        json_schema_extra={"vocabulary": ["containers"]})
    target: str = Field(min_length=1, description="where to put it: tray, basket or table",
                        json_schema_extra={"vocabulary": ["containers"]})


class PickAndPlace(Skill):
    """Move a supported visible object in the arm's workspace (approach, grasp,
    lift, carry, place). Fails honestly when the grasp misses or the object slips."""

    name = "pick_and_place"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    agent = "ur5e_arm"
    requires = (Arm, Gripper)
    Params = PickAndPlaceParams
    examples = (
        'put the cup in the basket',
        'move the book to the tray',
        'take the bottle off the tray and put it on the table',
        'place the sponge on the tray',
        'could you drop the pillbox into the basket',
        'put it back on the table',
        'chuck the bottle in the basket',
        'the book goes on the tray',
        'I need the pills on the table',
        'pick up the mug and set it on the tray',
        'tidy the bowls into the basket',
        'stick the sponge in the basket',
        'get the book out of the basket and onto the table',
        'bring the bottle over to the tray',
        'grab the cup and put it on the table',
        'tuck the remote away in the basket',
        'pop the mug onto the tray',
        'stash the book in the basket',
        'toss the sponge into the basket',
        'leave the bottle on the table',
        'return the cup to the tray',
    )
    sentences = (
        "(put|place|move) [the] {item_name} (from|off|out of) [the] {source} (in|into|onto|on|to) [the] {target}",
        "(pick up|take|grab|get) [the] {item_name} (from|off|out of) [the] {source} and (put|place|drop|move) "
        "(it|them) (in|into|onto|on|to) [the] {target}",
        "(put|place|move) [the] {item_name} (in|into|onto|on|to) [the] {target} (from|off) [the] {source}",
        "(put|place|move|drop) [the] {item_name} (in|into|onto|on|to) [the] {target}",
        "(pick up|take|grab) [the] {item_name} and (put|place|drop) (it|them) (in|into|onto|on|to) [the] {target}",
        "(tidy|clear) [the] {item_name} (in|into|onto|to) [the] {target}",
    )

    def execute(self, params: PickAndPlaceParams, ctx: SkillContext) -> SkillResult:
        try:
            cfg = physical_settings(ctx)
            arm = pick_device(ctx, Arm, cfg.arm, "arm")
            gripper = pick_device(ctx, Gripper, cfg.gripper, "gripper")
        except (LookupError, TypeError, ConnectionError) as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        if not (arm.is_active and gripper.is_active):
            return SkillResult.failure(ResultCode.UNAVAILABLE,
                                       f"arm {arm.name!r} and gripper {gripper.name!r} must be active")
        try:
            strategy = strategy_book(ctx).choose(GraspStrategy, cfg.pick_and_place, arm, gripper)
        except LookupError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        return strategy.pick_and_place(arm, gripper, params, ctx)
