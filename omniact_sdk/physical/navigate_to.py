"""``navigate_to`` over any MobileBase: named places are the base's configured
``locations``; the core's :class:`DriveToPlace` drives any base through
``go_to`` and status polling, a plugin may bring its own strategy."""

from __future__ import annotations

import time
from typing import Any

from pydantic import Field

from ..actions import ActionType, Domain, ResultCode, SkillResult
from ..hal import MobileBase, NavStatus, SafetyLimitError
from ..skills import Skill, SkillContext, SkillParams
from .settings import physical_settings, pick_device
from .strategies import NavigationStrategy, strategy_book

__all__ = ["DriveToPlace", "NavigateTo", "NavigateToParams"]


class NavigateToParams(SkillParams):
    target_location: str = Field(min_length=1, description="a named place: entrance, living_room, sofa, "
                                                           "corner_area, kitchen, manipulation_station")
    with_item: str = Field(default="none", description="item carried on the tray; 'none'")


class NavigateTo(Skill):
    """Drive the wheeled robot to a named place in the home; stops and reports
    when the way is blocked."""

    name = "navigate_to"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    agent = "keenon_robot"
    requires = (MobileBase,)
    Params = NavigateToParams
    examples = (
        'go to the kitchen',
        'head over to the living room',
        'drive to the front door',
        'come back to the station',
        'go to the couch',
        'roll over to the corner',
        'take yourself to the entrance',
        'move to the kitchen please',
        'return to the living room',
        'go back to the manipulation station',
        'make your way to the sofa',
        'wait by the front door',
        'stay in the kitchen',
    )
    sentences = (
        "(go|move|navigate|drive|head) [over] to [the] {target_location} [area]",
        "(go|come) (in|into) [the] {target_location}",
        "(visit|reach) [the] {target_location} [area]",
        "(return|come back) to [the] {target_location}",
    )

    def execute(self, params: NavigateToParams, ctx: SkillContext) -> SkillResult:
        try:
            cfg = physical_settings(ctx)
            base = pick_device(ctx, MobileBase, cfg.base, "base")
        except (LookupError, TypeError, ConnectionError) as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        if not base.is_active:
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"base {base.name!r} must be active")
        try:
            strategy = strategy_book(ctx).choose(NavigationStrategy, cfg.navigate_to, base)
        except LookupError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        return strategy.navigate(base, params, ctx)


class DriveToPlace(NavigationStrategy):
    """Any base: ``go_to`` the place, poll ``status`` until it is done, cancel
    on the skill's token, time out after ``4 x`` the straight-line time (at
    least ``min_timeout`` s). Progress is the straight-line distance covered."""

    name = "drive_to_place"

    def __init__(self, poll: float = 0.05, min_timeout: float = 60.0) -> None:
        self.poll = poll
        self.min_timeout = min_timeout

    def accepts(self, base: MobileBase) -> bool:
        return True

    def navigate(self, base: MobileBase, params: NavigateToParams, ctx: SkillContext) -> SkillResult:
        if params.with_item.strip().lower() not in ("", "none"):
            return SkillResult.failure(ResultCode.REJECTED, f"carrying {params.with_item!r} is not supported by "
                                                            f"{base.name!r}; use with_item='none'")
        try:
            place, pose = base.resolve(params.target_location)
        except SafetyLimitError as exc:
            return SkillResult.failure(ResultCode.REJECTED, str(exc))
        except LookupError as exc:
            return SkillResult.failure(ResultCode.NOT_FOUND, str(exc))
        t0 = time.monotonic()
        start = base.status().pose
        total = max(start.distance_to(pose), 1e-3)
        timeout = max(self.min_timeout, 4 * total / base.config.max_speed)
        ctx.progress(0.0, "start")
        state = base.go_to(place, wait=False)
        while not state.status.done:
            if ctx.cancel.wait(self.poll):
                base.cancel()
                self._settle(base)
                return SkillResult.failure(ResultCode.CANCELLED, f"navigation to {place} cancelled",
                                           location=base.status().location)
            if time.monotonic() - t0 > timeout:
                base.cancel()
                self._settle(base)
                return SkillResult.failure(ResultCode.TIMEOUT, f"did not reach {place} in time")
            state = base.status()
            ctx.progress(min(0.99, 1.0 - state.pose.distance_to(pose) / total), "navigate")
        data: dict[str, Any] = dict(location=state.location, target=place, status=state.status.value,
                                    duration=round(time.monotonic() - t0, 3))
        if state.status is NavStatus.ARRIVED:
            ctx.progress(1.0, "arrived")
            return SkillResult.success(f"arrived at the {place}", **data)
        return SkillResult.failure(ResultCode.FAILED, f"navigation {state.status.value}: {state.message}", **data)

    def _settle(self, base: MobileBase, timeout: float = 2.0) -> None:
        end = time.monotonic() + timeout
        while not base.status().status.done and time.monotonic() < end:
            time.sleep(self.poll)
