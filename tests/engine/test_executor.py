"""Executor behaviour without a simulator: cyber result codes, concurrency,
time limits, reflections, the e-stop latch and every way a monitor can fail."""

from __future__ import annotations

import threading
import time
from typing import Any, Callable

import pytest

from omniact_sdk.actions import ResultCode, SkillResult
from omniact_sdk.engine import Executor, ExecutorSettings
from omniact_sdk.hal import LifecycleState
from omniact_sdk.monitors.base import Anomaly


def fast_config(**kw: Any) -> ExecutorSettings:
    base: dict[str, Any] = dict(monitor_rate_hz=50, check_timeout_s=0.3, frame_timeout_s=0.4, halt_grace_s=1.0)
    base.update(kw)
    return ExecutorSettings(**base)


@pytest.mark.parametrize("code", ["OK", "TIMEOUT", "MISMATCH", "REJECTED", "UNAVAILABLE", "NOT_FOUND", "FAILED"])
def test_cyber_result_codes_pass_through(make_step: Callable[..., Any], code: str) -> None:
    reflections: list[Any] = []
    with Executor(reflections=reflections.append) as ex:
        fb = ex.execute(make_step(("cyber", {"code": code, "message": f"said {code}"})))
    out = fb.outcomes[0]
    assert out.result.code.value == code and out.result.message == f"said {code}"
    assert out.state_update == f"said {code}" and out.verdict is None
    assert fb.ok is (code == "OK")
    # Every failed cyber call leaves a reflection: what, probable cause, corrective strategy.
    assert len(reflections) == (0 if code == "OK" else 1)
    if reflections:
        r = reflections[0]
        assert r.skill == "cyber" and code in r.what and r.root_cause and r.corrective_strategy


def test_raising_skill_is_an_error_result(make_step: Callable[..., Any]) -> None:
    with Executor() as ex:
        out = ex.execute(make_step(("cyber", {"code": "RAISE"}))).outcomes[0]
    assert out.result.code is ResultCode.ERROR and "boom" in out.result.message


def test_cyber_time_limit(make_step: Callable[..., Any]) -> None:
    with Executor(config=ExecutorSettings(timeouts={"cyber": 0.2})) as ex:
        t0 = time.monotonic()
        out = ex.execute(make_step(("cyber", {"sleep": 5.0}))).outcomes[0]
    assert out.result.code is ResultCode.TIMEOUT and time.monotonic() - t0 < 2.0


def test_independent_calls_run_concurrently(make_step: Callable[..., Any]) -> None:
    with Executor() as ex:
        t0 = time.monotonic()
        fb = ex.execute(make_step(("cyber", {"sleep": 0.6, "message": "a"}), ("cyber", {"sleep": 0.6, "message": "b"}),
                                  ("cyber", {"sleep": 0.6, "message": "c"})))
        took = time.monotonic() - t0
    assert [o.result.message for o in fb.outcomes] == ["a", "b", "c"]  # call order kept
    assert took < 1.2, f"three 0.6 s calls took {took:.2f} s: not concurrent"


def test_reflections_reach_hierarchical_memory(make_step: Callable[..., Any]) -> None:
    from omniact_sdk.memory.hierarchical import HierarchicalMemory
    from omniact_sdk.memory.store import InMemoryStore

    mem = HierarchicalMemory(InMemoryStore())
    with Executor(reflections=mem) as ex:
        ex.execute(make_step(("cyber", {"code": "UNAVAILABLE", "message": "broker down"})))
    failures = mem.reflections("failure")
    assert len(failures) == 1 and "broker down" in failures[0].content
    assert failures[0].data["corrective_strategy"]


def test_physical_call_verified_and_state_update(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    mon = scripted(achieved=True)
    with Executor(rig, monitor=mon, config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 0.3}))).outcomes[0]
    assert out.result.code is ResultCode.OK and mon.verified == 1
    assert out.state_update == "scripted: achieved=True" and out.verdict["confidence"] == "high"
    assert out.result.data["monitor"]["checks"] >= 3
    assert any(f.endswith("#before") for f in out.frames) and any(f.endswith("#after") for f in out.frames)


def test_ok_skill_not_seen_to_succeed_is_a_mismatch(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    with Executor(rig, monitor=scripted(achieved=False), config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 0.2}))).outcomes[0]
    assert out.result.code is ResultCode.MISMATCH and "monitor saw otherwise" in out.result.message


def test_anomaly_halts_even_a_skill_that_ignores_its_token(rig: Any, make_step: Callable[..., Any],
                                                          scripted: Any) -> None:
    mon = scripted(lambda n: Anomaly("object_lost", "gone") if n == 5 else None)
    reflections: list[Any] = []
    with Executor(rig, monitor=mon, reflections=reflections.append, config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 3.0, "obey_cancel": False}))).outcomes[0]
        q = rig["arm"].get_state().joints[0]
        time.sleep(0.2)
        assert rig["arm"].get_state().joints[0] == q  # it stays stopped
    assert out.result.code is ResultCode.PREEMPTED
    pre = out.result.data["preemption"]
    assert pre["anomaly"]["kind"] == "object_lost" and pre["halted_wall"] >= pre["detected_wall"]
    assert rig["arm"].stops >= 1 and q < 2.0
    assert rig["arm"].state is LifecycleState.ACTIVE  # re-activated once the skill returned
    assert reflections and reflections[0].preempted


def test_crashing_monitor_still_halts(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    def crash(n: int) -> None:
        if n == 4:
            raise ZeroDivisionError("monitor bug")

    with Executor(rig, monitor=scripted(crash), config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 3.0}))).outcomes[0]
    assert out.result.code is ResultCode.PREEMPTED
    assert "ZeroDivisionError: monitor bug" in out.result.data["monitor_error"]
    assert rig["arm"].stops >= 1 and rig["arm"].get_state().joints[0] < 2.0


def test_hanging_monitor_halts(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    release = threading.Event()

    def hang(n: int) -> None:
        if n == 3:
            release.wait(10)

    with Executor(rig, monitor=scripted(hang), config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 3.0}))).outcomes[0]
        release.set()
    assert out.result.code is ResultCode.PREEMPTED and "longer than 0.3 s" in out.result.data["monitor_error"]
    assert rig["arm"].get_state().joints[0] < 2.0


def test_camera_loss_halts(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    def unplug(n: int) -> None:
        if n == 3:
            rig["cam"].broken = True

    with Executor(rig, monitor=scripted(unplug), config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 3.0}))).outcomes[0]
    assert out.result.code is ResultCode.PREEMPTED
    assert "no camera frames" in out.result.data["monitor_error"] and "camera unplugged" in out.result.data["monitor_error"]


def test_unseen_call_is_refused_or_started_as_configured(rig: Any, make_step: Callable[..., Any],
                                                          scripted: Any) -> None:
    rig["cam"].broken = True
    with Executor(rig, monitor=scripted(), config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 3.0}))).outcomes[0]
    assert out.result.code is ResultCode.UNAVAILABLE and "the monitor cannot see" in out.result.message
    assert "camera unplugged" in out.result.message and rig["arm"].get_state().joints[0] == 0.0
    with Executor(rig, monitor=scripted(), config=fast_config(refuse_unseen=False)) as ex:
        out = ex.execute(make_step(("move", {"to": 3.0}))).outcomes[0]
    assert out.result.code is ResultCode.PREEMPTED and "no camera frames" in out.result.data["monitor_error"]


def test_a_failed_camera_leaves_no_stale_frame(rig: Any) -> None:
    """The pump's latest frames never hold a picture from before a camera failed."""
    from omniact_sdk.memory.sensory import SensoryBuffer
    from omniact_sdk.engine.pump import FramePump

    pump = FramePump({"cam": rig["cam"]}, SensoryBuffer(maxlen=8))
    assert set(pump.capture()) == {"cam"} and set(pump.latest()[1]) == {"cam"}
    rig["cam"].broken = True
    assert pump.capture() == {} and pump.latest()[1] == {}
    assert "camera unplugged" in pump.errors[-1]


def test_emergency_stop_latches_and_refuses(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    with Executor(rig, monitor=scripted(), config=fast_config()) as ex:
        threading.Timer(0.3, ex.emergency_stop, args=("button pressed",)).start()
        out = ex.execute(make_step(("move", {"to": 3.0}))).outcomes[0]
        assert out.result.code is ResultCode.CANCELLED and out.result.data["emergency_stop"]
        assert rig["arm"].get_state().joints[0] < 1.0 and rig["arm"].state is LifecycleState.INACTIVE
        refused = ex.execute(make_step(("move", {"to": 0.1}))).outcomes[0]
        assert refused.result.code is ResultCode.REJECTED and "emergency stop is latched" in refused.result.message
        assert ex.execute(make_step(("cyber", {}))).outcomes[0].result.ok  # cyber calls still run
        ex.reset_emergency_stop()
        assert rig["arm"].state is LifecycleState.ACTIVE
        again = ex.execute(make_step(("move", {"to": rig["arm"].get_state().joints[0] + 0.1}))).outcomes[0]
        assert again.result.ok


def test_a_cancel_latched_before_the_start_reports_cancelled(rig: Any, make_step: Callable[..., Any],
                                                            scripted: Any) -> None:
    # The service cancels a request with the e-stop latch; a call it keeps from starting was
    # cancelled by the caller, not refused for safety. An operator's e-stop over it takes it over.
    with Executor(rig, monitor=scripted(), config=fast_config()) as ex:
        ex.emergency_stop("request r1 cancelled", cancel=True)
        out = ex.execute(make_step(("move", {"to": 0.5}))).outcomes[0]
        assert out.result.code is ResultCode.CANCELLED and "not started" in out.result.message
        assert rig["arm"].get_state().joints[0] < 0.1
        ex.emergency_stop("button pressed")
        refused = ex.execute(make_step(("move", {"to": 0.5}))).outcomes[0]
        assert refused.result.code is ResultCode.REJECTED
        ex.reset_emergency_stop()
        assert not ex.estop.for_cancel and ex.execute(make_step(("move", {"to": 0.2}))).outcomes[0].result.ok


def test_monitor_that_cannot_start_refuses_the_call(rig: Any, make_step: Callable[..., Any], scripted: Any) -> None:
    mon = scripted()
    mon.begin = lambda task, before: (_ for _ in ()).throw(RuntimeError("no calibration"))  # type: ignore[method-assign]
    with Executor(rig, monitor=mon, config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 1.0}))).outcomes[0]
    assert out.result.code is ResultCode.UNAVAILABLE and "was not started" in out.result.message
    assert rig["arm"].get_state().joints[0] == 0.0


def test_monitor_that_cannot_judge_leaves_the_skills_words(rig: Any, make_step: Callable[..., Any],
                                                         scripted: Any) -> None:
    with Executor(rig, monitor=scripted(achieved=None), config=fast_config()) as ex:
        out = ex.execute(make_step(("move", {"to": 0.3}))).outcomes[0]
    assert out.result.code is ResultCode.OK
    assert out.state_update == out.result.message  # not "scripted: achieved=None"
    assert out.verdict is not None  # the verdict is still recorded


def test_sense_calls_are_not_watched_or_verified(rig: Any, scripted: Any) -> None:
    from omniact_sdk.actions import ActionType, Domain
    from omniact_sdk.skills import Skill, SkillRegistry

    class Look(Skill):
        """Report what is visible."""

        name = "look"
        action_type = ActionType.SENSE
        domain = Domain.PHYSICAL

        def execute(self, params: Any, ctx: Any) -> SkillResult:
            return SkillResult.success("the cup is visible")

    reg = SkillRegistry()
    reg.register(Look())
    mon = scripted(achieved=False)
    with Executor(rig, monitor=mon, config=fast_config()) as ex:
        out = ex.execute(reg.validate_step({"next_step": {"action": "look"}})).outcomes[0]
    assert out.result.code is ResultCode.OK and out.state_update == "the cup is visible"
    assert mon.verified == 0


def test_halt_after_the_call_ended_leaves_devices_alone(rig: Any) -> None:
    from omniact_sdk.engine.watch import Halter
    from omniact_sdk.skills import CancelToken

    halter = Halter(CancelToken(), [rig["arm"]], None, latch=True)
    halter.close()
    rec = halter.halt("late anomaly")
    assert "ignored" in rec.reason and not halter.halted
    assert rig["arm"].state is LifecycleState.ACTIVE


def test_a_halt_whose_deactivate_fails_leaves_the_device_refusing_commands(rig: Any) -> None:
    """The error state: a half-done deactivate must not leave the arm accepting moves."""
    from omniact_sdk.engine.watch import Halter
    from omniact_sdk.hal import DeviceStateError
    from omniact_sdk.skills import CancelToken

    arm = rig["arm"]
    arm.faults.fail("deactivate", ConnectionError("controller link lost"))
    rec = Halter(CancelToken(), [arm], None, latch=True).halt("anomaly")
    assert any("controller link lost" in e for e in rec.errors)
    assert arm.state is LifecycleState.ERROR
    with pytest.raises(DeviceStateError, match="recover"):
        arm.move_joints([0.5, 0, 0, 0, 0, 0])
    arm.recover().configure().activate()
    assert arm.state is LifecycleState.ACTIVE
