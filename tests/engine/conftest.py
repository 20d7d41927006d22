"""Fixtures for executor tests: the core's mock arm (moves in a background
thread) and a camera whose picture follows it (real HAL subclasses, no
simulator), plus skills and monitors with known behaviour."""

from __future__ import annotations

import time
from typing import Any, Callable, Optional

import pytest
from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.hal import Camera, Frame
from omniact_sdk.monitors.base import Anomaly, Monitor, Verification, WatchSession, WatchTask
from omniact_sdk.monitors.verdict import Verdict
from omniact_sdk.skills import Skill, SkillContext, SkillParams, SkillRegistry
from omniact_sdk.testing.mock_hal import MockArm, MockArmConfig


class ArmCamera(Camera):
    """A 32x24 picture whose brightness follows the arm's joint 0."""

    def __init__(self, arm: MockArm, **kw: Any) -> None:
        super().__init__(**kw)
        self.arm = arm
        self.seq = 0
        self.broken = False

    def _do_read(self) -> Frame:
        import numpy as np

        if self.broken:
            raise ConnectionError("camera unplugged")
        self.seq += 1
        level = int(min(255, abs(self.arm.joints[0]) * 100))
        return Frame(image=np.full((24, 32, 3), level, dtype=np.uint8), timestamp=time.monotonic(),
                     camera=self.name, seq=self.seq)


class MoveParams(SkillParams):
    to: float = Field(default=3.0)
    obey_cancel: bool = True


class Move(Skill):
    """Physical: slide joint 0 to ``to`` and wait; with obey_cancel false it ignores its token
    and keeps commanding (a misbehaving policy)."""

    name = "move"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    Params = MoveParams

    def execute(self, params: MoveParams, ctx: SkillContext) -> SkillResult:
        arm = ctx.device("arm", MockArm)
        arm.move_joints([params.to, 0, 0, 0, 0, 0], wait=False)
        while abs(arm.get_state().joints[0] - params.to) > 1e-6:
            if params.obey_cancel and ctx.cancel.cancelled:
                arm.stop()
                return SkillResult.failure(ResultCode.CANCELLED, "cancelled")
            if not params.obey_cancel and not arm.get_state().moving:
                arm.move_joints([params.to, 0, 0, 0, 0, 0], wait=False)  # raises once the executor deactivated it
            time.sleep(0.01)
        return SkillResult.success(f"at {params.to}")


class CodeParams(SkillParams):
    code: str = "OK"
    sleep: float = 0.0
    message: str = "done"


class Cyber(Skill):
    """Cyber: sleep, then return the requested result code."""

    name = "cyber"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = CodeParams

    def execute(self, params: CodeParams, ctx: SkillContext) -> SkillResult:
        if params.code == "RAISE":
            raise RuntimeError("boom")
        ctx.cancel.wait(params.sleep)
        code = ResultCode(params.code)
        return SkillResult.success(params.message) if code.ok else SkillResult.failure(code, params.message)


class ScriptedSession(WatchSession):
    def __init__(self, behaviour: Callable[[int], Optional[Anomaly]]) -> None:
        self.behaviour = behaviour
        self.n = 0

    def check(self, frames: Any) -> Optional[Anomaly]:
        self.n += 1
        return self.behaviour(self.n)


class ScriptedMonitor(Monitor):
    """``behaviour(n)`` runs on the n-th check: return an Anomaly, None, raise or block."""

    name = "scripted"

    def __init__(self, behaviour: Callable[[int], Optional[Anomaly]] = lambda n: None,
                 achieved: Optional[bool] = True) -> None:
        self.behaviour = behaviour
        self.achieved = achieved
        self.verified = 0

    def begin(self, task: WatchTask, before: Any) -> WatchSession:
        return ScriptedSession(self.behaviour)

    def verify(self, task: WatchTask, before: Any, during: Any, after: Any) -> Verification:
        self.verified += 1
        return Verification(self.name, Verdict(state_update=f"scripted: achieved={self.achieved}",
                                               confidence="high"), self.achieved)


@pytest.fixture
def rig() -> Any:
    arm = MockArm(MockArmConfig(default_joint_speed=1.0), name="arm")  # joint 0 slides at 1 rad/s
    cam = ArmCamera(arm, name="cam")
    for d in (arm, cam):
        d.configure()
        d.activate()
    yield {"arm": arm, "cam": cam}
    for d in (arm, cam):
        d.shutdown()


@pytest.fixture
def registry() -> SkillRegistry:
    reg = SkillRegistry()
    reg.register(Move())
    reg.register(Cyber())
    return reg


def step(registry: SkillRegistry, *calls: tuple[str, dict[str, Any]]) -> Any:
    raw = [{"action": a, "parameters": p} for a, p in calls]
    return registry.validate_step({"next_step": raw if len(raw) > 1 else raw[0]})


@pytest.fixture
def make_step(registry: SkillRegistry) -> Callable[..., Any]:
    return lambda *calls: step(registry, *calls)


@pytest.fixture
def scripted() -> type[ScriptedMonitor]:
    return ScriptedMonitor
