"""``navigate_to`` over any MobileBase: named places are the base's configured
``locations``; the core's :class:`DriveToPlace` drives any base through
``go_to`` and status polling, a plugin may bring its own strategy."""

from __future__ import annotations

import time
from typing import Any

from pydantic import Field

from ..actions import ActionType, Domain, ResultCode, SkillResult
from ..hal import BaseState, MobileBase, NavFault, NavStatus, SafetyLimitError
from ..skills import Skill, SkillContext, SkillParams
from .settings import physical_settings, pick_device
from .strategies import NavigationStrategy, strategy_book

__all__ = ["DriveToPlace", "FAULT_CODES", "NavigateTo", "NavigateToParams", "result_code"]

#: The result code of a goal that ended (or was refused) with a fault; never OK.
FAULT_CODES: dict[NavFault, ResultCode] = {
    NavFault.ESTOP: ResultCode.REJECTED,
    NavFault.LOCALIZATION_LOST: ResultCode.UNAVAILABLE,
    NavFault.CHARGING: ResultCode.REJECTED,
    NavFault.BATTERY_LOW: ResultCode.REJECTED,
    NavFault.REJECTED: ResultCode.REJECTED,
    NavFault.PREEMPTED: ResultCode.PREEMPTED,
    NavFault.ABORTED: ResultCode.FAILED,
    NavFault.MISMATCH: ResultCode.MISMATCH,
    NavFault.LINK_LOST: ResultCode.UNAVAILABLE,
}


def result_code(state: BaseState) -> ResultCode:
    """The code of a finished goal: its fault's code, else OK only for ARRIVED."""
    if state.fault is not None:
        return FAULT_CODES[state.fault]
    return ResultCode.OK if state.status is NavStatus.ARRIVED else ResultCode.FAILED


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
        'come over to the sofa',
        'come to the kitchen',
        'scoot over to the entrance',
        'go stand next to the couch',
        # What the robot carries: "<on your tray>" and the thing are values, not words of
        # the skill (a question "is the pillbox on the tray?" must stay a look, and "move
        # my pillbox" a pick), and no thing of this home is named.
        'take the <plate> <on your tray> to the kitchen',
        'bring the <snacks> <on your tray> over to the couch',
        'carry it <on your tray> to the hallway',
        'deliver the <parcel> <on your tray> to the front door',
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
        try:
            start = base.status().pose
            total = max(start.distance_to(pose), 1e-3)
            timeout = max(self.min_timeout, 4 * total / base.config.max_speed)
            ctx.progress(0.0, "start")
            state = base.go_to(place, wait=False)
            remaining0 = state.distance_remaining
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
                ctx.progress(self._progress(state, pose, total, remaining0), "navigate")
                if remaining0 is None:
                    remaining0 = state.distance_remaining
        except (ConnectionError, TimeoutError) as exc:
            # The link died mid-goal: report it now; the driver stops the base when the link is back.
            self._try_cancel(base)
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"lost the base on the way to {place}: {exc}",
                                       target=place, duration=round(time.monotonic() - t0, 3))
        data: dict[str, Any] = dict(location=state.location, target=place, status=state.status.value,
                                    duration=round(time.monotonic() - t0, 3))
        if state.fault is not None:
            data["fault"] = state.fault.value
        code = result_code(state)
        if code is ResultCode.OK:
            ctx.progress(1.0, "arrived")
            return SkillResult.success(f"arrived at the {place}", **data)
        what = state.fault.value if state.fault is not None else state.status.value
        return SkillResult.failure(code, f"navigation {what}: {state.message}", **data)

    @staticmethod
    def _progress(state: BaseState, goal: Any, total: float, remaining0: Any) -> float:
        """Along the robot's own path when it reports distance remaining, else straight-line."""
        if state.distance_remaining is not None and remaining0:
            return max(0.0, min(0.99, 1.0 - state.distance_remaining / remaining0))
        return max(0.0, min(0.99, 1.0 - state.pose.distance_to(goal) / total))

    @staticmethod
    def _try_cancel(base: MobileBase) -> None:
        try:
            base.cancel()
        except (ConnectionError, TimeoutError):
            pass

    def _settle(self, base: MobileBase, timeout: float = 2.0) -> None:
        end = time.monotonic() + timeout
        while not base.status().status.done and time.monotonic() < end:
            time.sleep(self.poll)
