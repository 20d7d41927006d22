"""The executor: runs a validated planner step and returns structured feedback.

- Every call of a step runs in its own daemon thread (:mod:`.calls`), bounded
  per skill; independent calls run at once. A call reported with a code
  (TIMEOUT, CANCELLED) never acts afterwards: its :class:`~omniact_sdk.call_scope.CallScope`
  is closed, so SDK primitives refuse for it, and a skill with
  ``isolation = "process"`` runs in a child process killed at its time limit.
- Cyber calls: the skill's result code is the verification.
- Physical calls: a cancellable task with a time limit, watched by the monitor
  at ``monitor_rate_hz`` (:mod:`.watch`); on an anomaly the devices are halted
  at once and the call comes back PREEMPTED with the failure context (frames
  before / during / after, the anomaly, the verdict, the call). After every
  physical call the monitor's post-action check fills ``verdict`` and
  ``state_update`` (a call that reported OK but was not seen to succeed
  becomes MISMATCH).
- Every failed or preempted call yields a reflection for reflective memory.
- :meth:`Executor.emergency_stop` halts every device from any thread and
  latches; physical calls are REJECTED until :meth:`reset_emergency_stop`.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import os
import threading
import time
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

from pydantic import BaseModel, ConfigDict, Field

from ..actions import ActionType, CallOutcome, Domain, ResultCode, SkillResult, StepFeedback
from ..call_scope import CallScope, bound_scope
from ..errors import SkillFailure
from ..skills import CancelToken, SkillContext
from .calls import CallThreads, run_in_process
from .estop import EmergencyStop
from .pump import FramePump
from .reflection import FailureReflection, ReflectionSink, deliver, reflect
from .watch import Halter, Watcher, halt_devices

if TYPE_CHECKING:
    from ..hal.camera import Frame
    from ..hal.device import Device
    from ..memory.sensory import SensoryBuffer
    from ..monitors.base import Monitor, Verification
    from ..validation import BoundCall, ValidatedStep

__all__ = ["Executor", "ExecutorSettings"]

log = logging.getLogger("omniact.engine")


class ExecutorSettings(BaseModel):
    """Executor options (the deployment's ``[monitor]`` options may set them)."""

    model_config = ConfigDict(extra="forbid")

    monitor_rate_hz: float = Field(default=10.0, gt=0, le=120, description="frames sampled and checked per second")
    call_timeout_s: float = Field(default=120.0, gt=0, description="time limit of one call")
    timeouts: dict[str, float] = Field(default_factory=dict, description="per-skill time limits (s)")
    check_timeout_s: float = Field(default=2.0, gt=0, description="a monitor check running longer halts the devices")
    frame_timeout_s: float = Field(default=1.5, gt=0, description="no new camera frames for this long halts them")
    refuse_unseen: bool = Field(default=True, description="refuse a watched physical call when no camera gives a "
                                                          "frame before it starts (False: start it; the frame "
                                                          "timeout halts it)")
    halt_grace_s: float = Field(default=3.0, ge=0, description="how long a halted skill may take to return")
    latch_halt: bool = Field(default=True, description="deactivate halted devices until the skill has returned")
    max_workers: int = Field(default=4, ge=1, le=64, description="calls of one skill that may be unfinished at "
                             "once (running, or left behind after their time limit); more are refused UNAVAILABLE")
    isolate: list[str] = Field(default_factory=list, description="cyber skills to run in a child process that is "
                               "killed at the time limit (as isolation = 'process' in the skill)")
    during_frames: int = Field(default=3, ge=0, le=16, description="frames per camera kept as 'during'")
    verify: bool = Field(default=True, description="run the post-action check after physical calls")
    watch: bool = Field(default=True, description="watch physical calls while they run")
    halt_devices: dict[str, list[str]] = Field(
        default_factory=dict, description="skill -> device names to halt (default: every device that moves)")
    frames_dir: Optional[str] = Field(default=None, description="write before/during/after frames here (JPEG)")


class Executor:
    """Runs validated steps on one deployment's devices. Registry-independent:
    it needs the bound calls only. Thread-safe; one instance per deployment."""

    def __init__(
        self,
        devices: Optional[Mapping[str, "Device"]] = None,
        *,
        settings: Optional[Mapping[str, Any]] = None,
        resources: Optional[dict[str, Any]] = None,
        monitor: Optional["Monitor"] = None,
        sensory: Optional["SensoryBuffer"] = None,
        reflections: Optional[ReflectionSink] = None,
        cameras: Optional[Sequence[str]] = None,
        config: Optional[ExecutorSettings] = None,
        clock: Optional[Callable[[], float]] = None,
    ) -> None:
        from ..hal.camera import Camera
        from ..memory.sensory import SensoryBuffer

        self.devices: dict[str, "Device"] = dict(devices or {})
        self.settings = dict(settings or {})
        self.resources = resources if resources is not None else {}
        self.monitor = monitor
        self.sensory = sensory if sensory is not None else SensoryBuffer(maxlen=256)
        self.reflections = reflections
        self.config = config or ExecutorSettings()
        self.clock = clock
        names = list(cameras) if cameras is not None else [n for n, d in self.devices.items() if isinstance(d, Camera)]
        missing = [n for n in names if not isinstance(self.devices.get(n), Camera)]
        if missing:
            raise ValueError(f"frame sources {missing} are not camera devices of this executor; "
                             f"cameras: {[n for n, d in self.devices.items() if isinstance(d, Camera)]}")
        unknown = sorted({n for names in self.config.halt_devices.values() for n in names} - set(self.devices))
        if unknown:
            raise ValueError(f"halt_devices names devices this executor does not have: {unknown}; "
                             f"devices: {sorted(self.devices)}")
        self.pump = FramePump({n: self.devices[n] for n in names}, self.sensory, self.config.monitor_rate_hz)  # type: ignore[misc]
        self.estop = EmergencyStop()
        self._threads = CallThreads(self.config.max_workers)
        self._running: dict[int, Halter] = {}
        self._cyber_stops: dict[int, threading.Event] = {}  # set by the e-stop: a running cyber call is reported
        self._scopes: dict[int, CallScope] = {}  # calls whose skill has not returned
        self._running_lock = threading.Lock()
        self._ids = iter(range(1, 1 << 62))
        self.last_reflections: list[FailureReflection] = []
        self._estop_deactivated: set[str] = set()

    # -- safety ------------------------------------------------------------------
    def emergency_stop(self, reason: str = "emergency stop", *, cancel: bool = False) -> list[str]:
        """Halt every device and latch; callable from any thread. Returns device errors.

        ``cancel=True``: the latch serves a caller's cancel of the running request, so a
        physical call it keeps from starting is reported CANCELLED rather than REJECTED."""
        self.estop.trigger(reason, cancel=cancel)
        with self._running_lock:
            halters = list(self._running.values())
            stops = list(self._cyber_stops.values())
        for h in halters:
            h.halt(f"emergency stop: {reason}")
        for event in stops:
            event.set()
        devices = self._motion_devices()
        errors = halt_devices(devices)
        # Latched means inactive: no thread can command a device until the reset.
        for dev in devices:
            if dev.is_active:
                try:
                    dev.deactivate()
                    with self._running_lock:
                        self._estop_deactivated.add(dev.name)
                except Exception as exc:
                    errors.append(f"{dev.name}: deactivate: {exc}")
        for h in halters:
            with self._running_lock:
                self._estop_deactivated.update(d.name for d in h.deactivated)
            h.deactivated = []
        return errors

    def reset_emergency_stop(self) -> list[str]:
        """Clear the latch and re-activate the devices it deactivated. Returns device errors."""
        errors = []
        with self._running_lock:
            names, self._estop_deactivated = sorted(self._estop_deactivated), set()
        for name in names:
            dev = self.devices.get(name)
            if dev is not None and not dev.is_active:
                try:
                    dev.activate()
                except Exception as exc:
                    errors.append(f"{name}: activate: {exc}")
        self.estop.reset()
        return errors

    def _motion_devices(self) -> list["Device"]:
        from ..hal.camera import Camera

        return [d for d in self.devices.values() if not isinstance(d, Camera) and
                (hasattr(d, "stop") or hasattr(d, "cancel"))]

    def _halt_set(self, skill: str) -> list["Device"]:
        names = self.config.halt_devices.get(skill)
        if names is None:
            return self._motion_devices()
        return [self.devices[n] for n in names if n in self.devices]

    # -- running a step ----------------------------------------------------------
    def execute(self, step: "ValidatedStep") -> StepFeedback:
        """Run every call of ``step`` (concurrently) and collect the outcomes in call order."""
        calls = list(step.calls)
        number = calls[0].call.step_number if calls else 0
        self.last_reflections = []
        if not calls:
            return StepFeedback(step_number=number)
        if len(calls) == 1:
            outcomes = [self._guarded(calls[0])]
        else:
            # Each call waits in its own thread so that physical calls can be supervised side by side.
            with cf.ThreadPoolExecutor(max_workers=len(calls), thread_name_prefix="omniact-call") as waiters:
                outcomes = list(waiters.map(self._guarded, calls))
        return StepFeedback(step_number=number, outcomes=outcomes)

    def execute_call(self, bound: "BoundCall") -> CallOutcome:
        return self._guarded(bound)

    def _guarded(self, bound: "BoundCall") -> CallOutcome:
        try:
            outcome = self._run_call(bound)
        except Exception as exc:  # an executor bug must still come back as feedback
            log.exception("executor failed on %s", bound.name)
            outcome = CallOutcome(call=bound.call, result=SkillResult.failure(
                ResultCode.ERROR, f"executor error: {type(exc).__name__}: {exc}"))
        refl = reflect(outcome, Domain(bound.skill.domain))
        if refl is not None:
            self.last_reflections.append(refl)
            if self.reflections is not None:
                err = deliver(self.reflections, refl)
                if err:
                    outcome.result.data["reflection_error"] = err
        return outcome

    def _timeout(self, skill: str) -> float:
        return float(self.config.timeouts.get(skill, self.config.call_timeout_s))

    def _context(self, token: CancelToken, timeout: float, progress: Optional[Callable[[float, str], None]] = None
                 ) -> SkillContext:
        return SkillContext(devices=self.devices, settings=self.settings, resources=self.resources, cancel=token,
                            on_progress=progress, deadline=time.monotonic() + timeout)

    def _run_call(self, bound: "BoundCall") -> CallOutcome:
        if Domain(bound.skill.domain) is Domain.PHYSICAL:
            return self._run_physical(bound)
        return self._run_cyber(bound)

    # -- cyber -------------------------------------------------------------------
    def _isolated(self, bound: "BoundCall") -> bool:
        return getattr(bound.skill, "isolation", "thread") == "process" or bound.name in self.config.isolate

    def _start(self, bound: "BoundCall", ctx: SkillContext, scope: CallScope, call_id: int
               ) -> Optional["cf.Future[SkillResult]"]:
        """The skill in a thread of its own, bound to ``scope``; None when refused."""
        def run() -> SkillResult:
            try:
                with bound_scope(scope):
                    return _execute(bound, ctx)
            finally:
                with self._running_lock:
                    self._scopes.pop(call_id, None)

        with self._running_lock:
            self._scopes[call_id] = scope
        fut = self._threads.start(bound.name, run)
        if fut is None:
            with self._running_lock:
                self._scopes.pop(call_id, None)
        return fut

    def _run_cyber(self, bound: "BoundCall") -> CallOutcome:
        token = CancelToken()
        timeout = self._timeout(bound.name)
        ctx = self._context(token, timeout)
        call_id = next(self._ids)
        stop = threading.Event()
        with self._running_lock:
            self._cyber_stops[call_id] = stop
        try:
            if self._isolated(bound):
                result = run_in_process(bound, ctx, timeout, _execute, stop)
            else:
                result = self._wait_cyber(bound, ctx, token, timeout, stop, call_id)
        finally:
            with self._running_lock:
                self._cyber_stops.pop(call_id, None)
        return CallOutcome(call=bound.call, result=result, state_update=result.message)

    def _wait_cyber(self, bound: "BoundCall", ctx: SkillContext, token: CancelToken, timeout: float,
                    stop: threading.Event, call_id: int) -> SkillResult:
        scope = CallScope(bound.name)
        fut = self._start(bound, ctx, scope, call_id)
        if fut is None:
            return self._threads.refusal(bound.name)
        deadline = time.monotonic() + timeout
        while True:
            try:
                return fut.result(timeout=max(0.0, min(0.05, deadline - time.monotonic())))
            except cf.TimeoutError:
                pass
            if stop.is_set():
                code, reason = ResultCode.CANCELLED, f"stopped by the emergency stop ({self.estop.reason})"
            elif time.monotonic() >= deadline:
                code, reason = ResultCode.TIMEOUT, f"{bound.name} did not finish within {timeout:g} s"
            else:
                continue
            if fut.done():
                return fut.result()  # it finished in the same instant
            scope.close(code.value)  # from here on it may not act: the planner hears it did not
            token.cancel(reason)
            data = {"emergency_stop": True} if code is ResultCode.CANCELLED else {}
            return SkillResult.failure(code, reason + "; it was cancelled and cannot act any more", **data)

    # -- physical ----------------------------------------------------------------
    def _run_physical(self, bound: "BoundCall") -> CallOutcome:
        from ..monitors.base import WatchTask

        if self.estop.latched:
            if self.estop.for_cancel:  # the cancel landed between the plan and the start
                return CallOutcome(call=bound.call, result=SkillResult.failure(
                    ResultCode.CANCELLED, f"{bound.name} was not started: {self.estop.reason}", emergency_stop=True))
            return CallOutcome(call=bound.call, result=SkillResult.failure(
                ResultCode.REJECTED, f"emergency stop is latched ({self.estop.reason}); physical calls are refused "
                                     "until reset_emergency_stop()", emergency_stop=True))
        task = WatchTask.from_call(bound)
        token = CancelToken()
        timeout = self._timeout(bound.name)
        halter = Halter(token, self._halt_set(bound.name), self.clock, latch=self.config.latch_halt)
        call_id = next(self._ids)
        # A sense call moves nothing: its result is the observation, not something to verify.
        monitored = (self.monitor is not None and bool(self.pump.cameras)
                     and ActionType(bound.skill.action_type) is not ActionType.SENSE)
        before = self.pump.capture() if monitored else {}
        if monitored and not before and self.config.refuse_unseen:
            return CallOutcome(call=bound.call, result=SkillResult.failure(
                ResultCode.UNAVAILABLE, f"the monitor cannot see: no camera gave a frame "
                                        f"({'; '.join(self.pump.errors[-len(self.pump.cameras):])}); "
                                        f"{bound.name} was not started", monitor_error="no camera frames"))
        t_start = time.monotonic()
        watcher: Optional[Watcher] = None
        if monitored and self.config.watch:
            try:
                session = self.monitor.begin(task, before)  # type: ignore[union-attr]
            except Exception as exc:
                return CallOutcome(call=bound.call, result=SkillResult.failure(
                    ResultCode.UNAVAILABLE, f"the monitor could not start ({type(exc).__name__}: {exc}); "
                                            f"{bound.name} was not started", monitor_error=str(exc)))
            watcher = Watcher(session, self.pump, halter, frame_timeout_s=self.config.frame_timeout_s, name=bound.name)
        with self._running_lock:
            self._running[call_id] = halter
        if self.estop.latched:  # latched while we were preparing
            halter.halt("emergency stop")
        progress: list[tuple[float, str]] = []
        try:
            if watcher is not None:
                self.pump.acquire()
                watcher.start()
            scope = CallScope(bound.name)
            fut = self._start(bound, self._context(token, timeout, lambda f, n: progress.append((f, n))), scope,
                              call_id)
            if fut is None:
                result = self._threads.refusal(bound.name)
            else:
                result = self._supervise(fut, watcher, halter, timeout)
                if not fut.done():
                    scope.close(result.code.value)  # left behind: its device commands are refused from now on
            if watcher is not None:
                watcher.stop()
            halter.close()  # from here on a late anomaly cannot touch the devices
            if not self.estop.latched:  # returned, or left behind and refused: the next call may use them
                errors = halter.restore()
                if errors:
                    result.data["restore_errors"] = errors
        finally:
            if watcher is not None:
                watcher.stop()
                self.pump.release()
                try:
                    watcher.session.close()
                except Exception:
                    pass
            with self._running_lock:
                self._running.pop(call_id, None)
        t_end = time.monotonic()
        after = self.pump.capture() if monitored else {}
        return self._package(bound, task, result, watcher, halter, before, after, t_start, t_end, progress)

    def _supervise(self, fut: "cf.Future[SkillResult]", watcher: Optional[Watcher], halter: Halter,
                   timeout: float) -> SkillResult:
        deadline = time.monotonic() + timeout
        halted_at: Optional[float] = None
        while True:
            try:
                return fut.result(timeout=0.01)
            except cf.TimeoutError:
                pass
            now = time.monotonic()
            if watcher is not None and watcher.stuck_for() > self.config.check_timeout_s:
                watcher.fail(f"a monitor check took longer than {self.config.check_timeout_s:g} s")
            if now > deadline and not halter.halted:
                halter.halt("time limit")
            if halter.halted:
                halted_at = halted_at or now
                if now - halted_at > self.config.halt_grace_s:
                    # The devices are stopped; the skill's thread did not return and is left behind.
                    return SkillResult.failure(ResultCode.CANCELLED, "the skill did not return after the halt "
                                                                     f"within {self.config.halt_grace_s:g} s")

    def _package(self, bound: "BoundCall", task: Any, result: SkillResult, watcher: Optional[Watcher],
                 halter: Halter, before: dict[str, "Frame"], after: dict[str, "Frame"], t_start: float,
                 t_end: float, progress: list[tuple[float, str]]) -> CallOutcome:
        data = dict(result.data)
        code, message = result.code, result.message
        rec = halter.record
        if watcher is not None:
            data["monitor"] = watcher.summary()
        if rec is not None:
            preemption: dict[str, Any] = {"reason": rec.reason, "halted_wall": rec.wall, "halted_clock": rec.clock,
                                          "device_errors": rec.errors}
            if watcher is not None and watcher.anomaly is not None:
                a = watcher.anomaly
                preemption["anomaly"] = a.as_dict()
                preemption["detected_wall"] = watcher.detected_at
                preemption["frame_wall"] = a.timestamp
                code, message = ResultCode.PREEMPTED, f"halted by the monitor: {a.message}"
            elif watcher is not None and watcher.error is not None:
                data["monitor_error"] = watcher.error
                preemption["anomaly"] = {"kind": "monitor_error", "message": watcher.error}
                code, message = ResultCode.PREEMPTED, f"halted because the monitor failed: {watcher.error}"
            elif self.estop.latched or rec.reason.startswith("emergency stop"):
                code, message = ResultCode.CANCELLED, f"halted by the emergency stop ({self.estop.reason})"
                data["emergency_stop"] = True
            elif rec.reason == "time limit":
                code, message = ResultCode.TIMEOUT, f"{bound.name} did not finish within {self._timeout(bound.name):g} s; devices halted"
            data["preemption"] = preemption
            if result.message and result.message != message:
                data["skill_message"] = result.message
        if progress:
            data["last_progress"] = {"fraction": round(progress[-1][0], 3), "note": progress[-1][1]}
        during = self._during(before, t_start, t_end)
        verdict: Optional[dict[str, Any]] = None
        state_update = message
        if self.monitor is not None and self.config.verify and before and after:
            ver = self._verify(task, before, during, after, data)
            if ver is not None:
                verdict = ver.verdict.as_dict()
                if ver.achieved is not None:  # the monitor judged: its words are the state update
                    state_update = ver.verdict.state_update or state_update
                data["verification"] = {"monitor": ver.monitor, "achieved": ver.achieved,
                                        "latency_ms": round(ver.latency_s * 1000, 3)}
                if code is ResultCode.OK and ver.achieved is False:
                    code = ResultCode.MISMATCH
                    data.setdefault("skill_message", result.message)
                    message = f"{bound.name} reported success, but the monitor saw otherwise: {ver.verdict.state_update}"
        frames = self._frame_refs(before, during, after)
        return CallOutcome(call=bound.call, result=SkillResult(code=code, message=message, data=data),
                           verdict=verdict, state_update=state_update, frames=frames)

    def _verify(self, task: Any, before: Any, during: Any, after: Any, data: dict[str, Any]) -> Optional["Verification"]:
        try:
            return self.monitor.verify(task, before, during, after)  # type: ignore[union-attr]
        except Exception as exc:  # reported, never swallowed
            data["verification_error"] = f"{type(exc).__name__}: {exc}"
            return None

    def _during(self, before: dict[str, "Frame"], t0: float, t1: float) -> list[dict[str, "Frame"]]:
        n = self.config.during_frames
        if n == 0:
            return []
        per_cam = {c: self.sensory.window(c, t0, t1) for c in before}
        count = min((len(v) for v in per_cam.values()), default=0)
        if count == 0:
            return []
        picks = sorted({round(i * (count - 1) / max(n - 1, 1)) for i in range(n)}) if count > 1 else [0]
        return [{c: frames[min(i, len(frames) - 1)] for c, frames in per_cam.items()} for i in picks]

    def _frame_refs(self, before: dict[str, "Frame"], during: list[dict[str, "Frame"]], after: dict[str, "Frame"]
                    ) -> list[str]:
        labelled = [("before", before)] + [(f"during{i}", d) for i, d in enumerate(during)] + [("after", after)]
        out_dir = self.config.frames_dir
        refs = []
        for label, frames in labelled:
            for cam, f in sorted(frames.items()):
                if out_dir:
                    from ..models.images import encode_jpeg

                    os.makedirs(out_dir, exist_ok=True)
                    path = os.path.join(out_dir, f"{label}_{cam}_{f.seq:06d}.jpg")
                    with open(path, "wb") as fh:
                        fh.write(encode_jpeg(f.image))
                    refs.append(path)
                else:
                    refs.append(f"sensory://{cam}/{f.seq}#{label}")
        return refs

    # -- teardown ----------------------------------------------------------------
    def close(self) -> None:
        """Stop the frame pump and the monitor; calls still unfinished may not act any more."""
        with self._running_lock:
            scopes = list(self._scopes.values())
        for scope in scopes:
            scope.close("CANCELLED (the executor closed)")
        self.pump.close()
        if self.monitor is not None:
            self.monitor.close()

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _execute(bound: "BoundCall", ctx: SkillContext) -> SkillResult:
    try:
        out = bound.skill.execute(bound.params, ctx)
    except SkillFailure as exc:  # an expected failure the skill let through
        return exc.to_result()
    except Exception as exc:  # a skill must not raise, but one that does is a result, not a crash
        log.warning("skill %s raised", bound.name, exc_info=True)
        return SkillResult.failure(ResultCode.ERROR, f"{bound.name} raised {type(exc).__name__}: {exc}")
    if not isinstance(out, SkillResult):
        return SkillResult.failure(ResultCode.ERROR, f"{bound.name} returned {type(out).__name__}, not a SkillResult")
    return out
