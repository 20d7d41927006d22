"""A call reported with a code never acts afterwards; hung calls cannot starve
others; ``omniact run`` ends when its run ends, whatever a skill still does."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any, Callable

from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.builtin import Speak
from omniact_sdk.engine import Executor, ExecutorSettings
from omniact_sdk.skills import CancelToken, Skill, SkillContext, SkillParams, SkillRegistry
from omniact_sdk.testing.mock_hal import MockArm, MockArmConfig

from .conftest import RawServer, omniact


class LateParams(SkillParams):
    url: str = ""
    delay: float = Field(default=1.0)
    path: str = ""


class LatePost(Skill):
    """Ignores its token, then POSTs with an HTTP client of its own making (as a
    plugin that builds its own client would): a notification, a door."""

    name = "late_post"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = LateParams

    def execute(self, params: LateParams, ctx: SkillContext) -> SkillResult:
        from omniact_web_tools.safe_http import HttpPolicy, SafeHttpClient

        time.sleep(params.delay)
        client = SafeHttpClient(HttpPolicy(retries=0), [params.url], cancel=CancelToken())
        client.request("POST", params.url + "/notify", json_body={"text": "door open"})
        return SkillResult.success("posted")


class LateMove(Skill):
    """A cyber skill that ignores its token, then commands a HAL device."""

    name = "late_move"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = LateParams

    def execute(self, params: LateParams, ctx: SkillContext) -> SkillResult:
        time.sleep(params.delay)
        ctx.device("arm", MockArm).move_joints([1.0, 0, 0, 0, 0, 0], wait=False)
        return SkillResult.success("moved")


class LateFile(Skill):
    """Cannot be cancelled (raw file I/O no SDK guard sees): it declares process isolation."""

    name = "late_file"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = LateParams
    isolation = "process"

    def execute(self, params: LateParams, ctx: SkillContext) -> SkillResult:
        time.sleep(params.delay)
        Path(params.path).write_text("acted")
        return SkillResult.success("wrote")


class Stuck(Skill):
    """Blocks until released, ignoring its token."""

    name = "stuck"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    release = threading.Event()

    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        self.release.wait(30)
        return SkillResult.success("released")


class LeftBehind(Skill):
    """Physical: ignores its token and, for 3 s, keeps trying to move the arm."""

    name = "left_behind"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL

    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        arm = ctx.device("arm", MockArm)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            try:
                arm.move_joints([1.0, 0, 0, 0, 0, 0], wait=False)
            except Exception:
                pass  # refused while deactivated, or for good once reported
            time.sleep(0.05)
        return SkillResult.success("gave up")


def _registry(*skills: Skill) -> SkillRegistry:
    reg = SkillRegistry()
    for s in skills:
        reg.register(s)
    return reg


def _step(reg: SkillRegistry, *calls: tuple[str, dict[str, Any]]) -> Any:
    next_step = [{"action": a, "parameters": p} for a, p in calls]
    return reg.validate_step({"next_step": next_step if len(next_step) > 1 else next_step[0]})


def _ok_server(raw_server: Callable[..., RawServer]) -> RawServer:
    def answer(conn: Any) -> None:
        conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\nConnection: close\r\n\r\nok")

    return raw_server(answer)


def test_a_timed_out_http_call_never_posts_afterwards(raw_server: Callable[..., RawServer]) -> None:
    server = _ok_server(raw_server)
    reg = _registry(LatePost())
    with Executor(config=ExecutorSettings(call_timeout_s=0.2)) as ex:
        out = ex.execute(_step(reg, ("late_post", {"url": server.url, "delay": 1.5}))).outcomes[0]
        assert out.result.code is ResultCode.TIMEOUT
        time.sleep(2.0)  # the skill wakes up and tries
    assert server.requests == []


def test_a_timed_out_call_never_commands_a_device_afterwards() -> None:
    arm = MockArm(MockArmConfig(), name="arm")
    arm.configure()
    arm.activate()
    reg = _registry(LateMove())
    with Executor({"arm": arm}, config=ExecutorSettings(call_timeout_s=0.2)) as ex:
        out = ex.execute(_step(reg, ("late_move", {"delay": 1.5}))).outcomes[0]
        assert out.result.code is ResultCode.TIMEOUT
        time.sleep(2.0)
    assert arm.commands == []


def test_a_call_that_cannot_be_cancelled_runs_isolated_and_is_killed(tmp_path: Path) -> None:
    target = tmp_path / "acted.txt"
    reg = _registry(LateFile())
    with Executor(config=ExecutorSettings(call_timeout_s=0.5)) as ex:
        out = ex.execute(_step(reg, ("late_file", {"delay": 2.0, "path": str(target)}))).outcomes[0]
        assert out.result.code is ResultCode.TIMEOUT and "killed" in out.result.message
    with Executor(config=ExecutorSettings(call_timeout_s=30)) as ex:  # isolated, and it finishes: its result
        ok = ex.execute(_step(reg, ("late_file", {"delay": 0.0, "path": str(tmp_path / "fast.txt")}))).outcomes[0]
    time.sleep(2.0)
    assert not target.exists()
    assert ok.result.code is ResultCode.OK and (tmp_path / "fast.txt").read_text() == "acted"


def test_a_physical_skill_left_behind_cannot_move_the_reactivated_arm() -> None:
    arm = MockArm(MockArmConfig(), name="arm")
    arm.configure()
    arm.activate()
    reg = _registry(LeftBehind())
    with Executor({"arm": arm}, config=ExecutorSettings(call_timeout_s=0.2, halt_grace_s=0.2)) as ex:
        out = ex.execute(_step(reg, ("left_behind", {}))).outcomes[0]
        assert out.result.code is ResultCode.TIMEOUT  # halted at its limit
        assert "did not return" in out.result.data["skill_message"]  # and left behind
        assert arm.is_active  # ready for the next call at once
        moves = len(arm.commands)
        time.sleep(1.0)  # the thread left behind keeps trying
        assert len(arm.commands) == moves


def test_hung_calls_do_not_starve_other_skills() -> None:
    Stuck.release.clear()
    reg = _registry(Stuck(), Speak())
    spoken: list[str] = []
    try:
        with Executor(config=ExecutorSettings(call_timeout_s=0.2), resources={"speech_out": spoken.append}) as ex:
            hung = [ex.execute(_step(reg, ("stuck", {}))).outcomes[0].result.code for _ in range(10)]
            said = ex.execute(_step(reg, ("speak", {"message": "still here"}))).outcomes[0]
    finally:
        Stuck.release.set()
    assert hung[:4] == [ResultCode.TIMEOUT] * 4
    assert set(hung[4:]) == {ResultCode.UNAVAILABLE}  # bounded per skill: not started at all
    assert said.result.code is ResultCode.OK and spoken == ["still here"]


def test_the_emergency_stop_ends_a_running_cyber_call_at_once() -> None:
    Stuck.release.clear()
    reg = _registry(Stuck())
    try:
        with Executor(config=ExecutorSettings(call_timeout_s=60)) as ex:
            threading.Timer(0.3, ex.emergency_stop, args=("test",)).start()
            t0 = time.monotonic()
            out = ex.execute(_step(reg, ("stuck", {}))).outcomes[0]
            took = time.monotonic() - t0
    finally:
        Stuck.release.set()
    assert out.result.code is ResultCode.CANCELLED and out.result.data["emergency_stop"]
    assert took < 30  # not the 60 s time limit


def test_cyber_calls_still_run_after_an_emergency_stop() -> None:
    """The documented rule: the latch refuses physical calls only (the agent loop ends the run)."""
    reg = _registry(Speak())
    spoken: list[str] = []
    with Executor(resources={"speech_out": spoken.append}) as ex:
        ex.emergency_stop("test")
        out = ex.execute(_step(reg, ("speak", {"message": "stopped"}))).outcomes[0]
    assert out.result.code is ResultCode.OK and spoken == ["stopped"]


def _deployment(tmp_path: Path, calls: list[dict[str, Any]], timeout: float = 1.0) -> Path:
    """A deployment file: the test plugin, a scripted planner making ``calls``, SQLite memory."""
    lines = ['name = "probe"', "[plugins]", 'only = ["test.hang"]', "[planner]", 'name = "scripted"',
             "[memory]", 'backend = "sqlite"', f'options = {{ path = "{tmp_path / "memory.db"}" }}',
             "[settings.executor]", f"call_timeout_s = {timeout}"]
    for call in calls:
        params = ", ".join(f"{k} = {json.dumps(v)}" for k, v in call["parameters"].items())
        lines += ["[[planner.options.calls]]", f'action = "{call["action"]}"', f"parameters = {{ {params} }}"]
    path = tmp_path / "probe.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_omniact_run_exits_when_the_run_is_done_although_a_skill_hangs(tmp_path: Path, probe_site: Path) -> None:
    config = _deployment(tmp_path, [{"action": "hang_forever", "parameters": {"seconds": 120}},
                                    {"action": "speak", "parameters": {"message": "done"}}])
    proc = omniact("run", "probe", "--no-monitor", "--config", str(config), "--runs-dir", str(tmp_path / "runs"),
                   site=probe_site)
    try:
        out, err = proc.communicate(timeout=40)  # the hung skill sleeps 120 s
    finally:
        proc.kill()
    assert "TIMEOUT" in out, err
    assert proc.returncode == 1  # a step failed: not a clean "done"
