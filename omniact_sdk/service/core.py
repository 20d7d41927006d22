"""The service behind ``omniact serve``: one started :class:`~omniact_sdk.session.Session`
kept up for many requests, with a queue, cancellation, the e-stop, readiness,
metrics and run-folder retention. No web framework here (see :mod:`.app`).

Concurrency policy: **one request at a time**, first come first served, in one
worker thread; up to ``queue_size`` more wait. A request may turn out physical
at any step (the planner decides step by step), and the agent, planner and
memory of a session are not shared between two loops, so cyber-only requests
are not run concurrently either. HTTP calls (status, e-stop, readiness) are
answered at once whatever the worker does.

Cancelling the running request uses the executor's emergency stop (devices
halted, the running call reported CANCELLED and barred from acting, memory
records it); the latch is cleared again when that request has ended, unless
someone pressed the e-stop meanwhile. An e-stop (``POST /v1/estop``) latches
until ``POST /v1/estop/reset``: queued requests are cancelled and new ones
refused (409) while it is latched.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections import OrderedDict, deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from ..config import Deployment
from ..errors import OmniActError
from .events import EventBus
from .health import Readiness, readiness
from .retention import prune_runs
from .settings import ServeSettings

__all__ = ["EStopLatched", "QueueFull", "RequestRecord", "Service", "ServiceClosed"]

log = logging.getLogger("omniact.service")

# Outcomes of a request that has ended, beyond the agent's own (done, failed, estop, ...).
CANCELLED = "cancelled"
ENDED = {"done", "failed", "step_limit", "needs_human", "estop", "error", CANCELLED}


class ServiceError(OmniActError):
    status = 400


class QueueFull(ServiceError):
    status = 429


class EStopLatched(ServiceError):
    status = 409


class ServiceClosed(ServiceError):
    status = 503


@dataclass
class RequestRecord:
    id: str
    text: str
    source: str = "text"  # text | speech
    status: str = "queued"  # queued | running | one of ENDED
    submitted: float = field(default_factory=time.time)
    started: Optional[float] = None
    finished: Optional[float] = None
    final_report: Optional[str] = None
    question: Optional[str] = None
    error: Optional[str] = None
    run_dir: Optional[str] = None
    steps: list[dict[str, Any]] = field(default_factory=list)
    cancel_requested: bool = False
    done: threading.Event = field(default_factory=threading.Event, repr=False)

    @property
    def ended(self) -> bool:
        return self.status in ENDED

    def summary(self) -> dict[str, Any]:
        return {"id": self.id, "text": self.text, "source": self.source, "status": self.status,
                "submitted": self.submitted, "started": self.started, "finished": self.finished,
                "final_report": self.final_report, "question": self.question, "error": self.error,
                "steps": len(self.steps), "report": f"/v1/requests/{self.id}/report" if self.run_dir else None}

    def as_json(self) -> dict[str, Any]:
        return {**self.summary(), "steps": [_step_view(self.id, s) for s in self.steps],
                "run_dir": self.run_dir}


def _step_view(request_id: str, record: dict[str, Any]) -> dict[str, Any]:
    """A step record with frame paths as URLs of this service."""
    outcomes = []
    for o in record.get("outcomes") or []:
        result = o.get("result") or {}
        verification = (result.get("data") or {}).get("verification")
        outcomes.append({"action": (o.get("call") or {}).get("action"),
                         "parameters": (o.get("call") or {}).get("parameters"),
                         "code": result.get("code"), "message": result.get("message"),
                         "state_update": o.get("state_update"), "verdict": o.get("verdict"),
                         "verification": verification,
                         "frames": [f"/v1/requests/{request_id}/files/{ref}" for ref in o.get("frames") or []
                                    if not str(ref).startswith("/")]})
    planner = record.get("planner_step") or {}
    return {"step_number": record.get("step_number"), "t_start": record.get("t_start"),
            "t_end": record.get("t_end"), "memory_tokens": record.get("memory_tokens"),
            "thought": planner.get("thought") or planner.get("reasoning"),
            "validation_error": record.get("validation_error"), "outcomes": outcomes}


class Service:
    """``with Service(deployment) as svc: rec = svc.submit("turn on the light"); rec.done.wait()``"""

    def __init__(self, deployment: Deployment, *, settings: Optional[ServeSettings] = None,
                 runs_root: Optional[Path] = None, memory: Optional[dict[str, Any]] = None,
                 planner: Any = None, monitor: bool = True, metrics: Any = None) -> None:
        from ..session import Session
        from ..trace import default_runs_dir

        self.deployment = deployment
        self.settings = settings or ServeSettings()
        self.runs_root = Path(runs_root) if runs_root is not None else default_runs_dir()
        self.bus = EventBus()
        self.metrics = metrics
        self.session = Session(deployment, planner=planner, monitor=monitor, memory=memory,
                               runs_root=self.runs_root, on_event=self._on_agent_event,
                               max_steps=self.settings.max_steps)
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._queue: deque[RequestRecord] = deque()
        self._records: OrderedDict[str, RequestRecord] = OrderedDict()
        self._current: Optional[RequestRecord] = None
        self._cancel_latched = False  # the e-stop latch is ours (a cancel), to clear when the request ends
        self._closing = False
        self._closed = False
        self._stop_cancelled: Optional[RequestRecord] = None  # the request a stop signal cancelled
        self._worker: Optional[threading.Thread] = None
        self._frames_lock = threading.Lock()  # readiness reads cameras only while no request does
        self._ready_cache: Optional[Readiness] = None
        self.started_at: Optional[float] = None

    # -- lifecycle ---------------------------------------------------------------
    def start(self) -> "Service":
        self.session.start()
        self.runs_root.mkdir(parents=True, exist_ok=True)
        self.prune()
        self._worker = threading.Thread(target=self._work, name="omniact-serve-worker", daemon=True)
        self._worker.start()
        self.started_at = time.time()
        self.bus.publish("service", text="started", deployment=self.deployment.name)
        return self

    def close(self, timeout: Optional[float] = None) -> dict[str, Any]:
        """Stop taking requests, cancel what waits and what runs (devices halted),
        wait for the worker (bounded), then close the session: devices shut down,
        memory closed. Returns what was done, for the log."""
        timeout = self.settings.shutdown_timeout_s if timeout is None else timeout
        with self._lock:
            if self._closed:
                return {"already": True}
            self._closed = self._closing = True
            waiting = list(self._queue)
            self._queue.clear()
            current = self._current or self._stop_cancelled
            self._wake.notify_all()
        for rec in waiting:
            self._end(rec, CANCELLED, error="the service stopped")
        if current is not None and not current.ended and current is not self._stop_cancelled:
            current.cancel_requested = True
            self._cancel_running(current, "the service is stopping")
        worker_done = True
        if self._worker is not None:
            self._worker.join(timeout)
            worker_done = not self._worker.is_alive()
        devices: dict[str, str] = {}
        executor = self.session.executor
        if executor is not None:  # make sure, whatever the worker did: nothing moves after this
            executor.emergency_stop("the service is stopping")
        self.session.close()
        for name, dev in self.session.runtime.devices.items():
            devices[name] = dev.state.value
        self.bus.publish("service", text="stopped", devices=devices)
        return {"cancelled_running": current.id if current is not None else None, "cancelled_waiting":
                [r.id for r in waiting], "worker_finished": worker_done, "devices": devices}

    def halt_now(self, reason: str) -> None:
        """A signal came: stop taking requests and cancel the running one now
        (devices halted); :meth:`close` finishes the job."""
        with self._lock:
            self._closing = True
            current = self._current
            self._wake.notify_all()
        if current is not None and not current.ended:
            current.cancel_requested = True
            self._stop_cancelled = current
            self._cancel_running(current, reason)

    def __enter__(self) -> "Service":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- requests ----------------------------------------------------------------
    def submit(self, text: str, *, source: str = "text") -> RequestRecord:
        text = (text or "").strip()
        if not text:
            raise ServiceError("the request is empty")
        if len(text) > 4096:
            raise ServiceError("the request is longer than 4,096 characters")
        executor = self.session.executor
        with self._lock:
            if self._closing:
                raise ServiceClosed("the service is stopping")
            if executor is not None and executor.estop.latched and not self._cancel_latched:
                raise EStopLatched(f"emergency stop latched ({executor.estop.reason}); "
                                   "POST /v1/estop/reset first")
            if len(self._queue) >= self.settings.queue_size:
                raise QueueFull(f"{len(self._queue)} requests are waiting (queue_size "
                                f"{self.settings.queue_size}); try again later")
            rec = RequestRecord(id=uuid.uuid4().hex[:12], text=text, source=source)
            self._records[rec.id] = rec
            while len(self._records) > self.settings.keep_requests:  # old requests live on in their run folders
                oldest = next(iter(self._records.values()))
                if not oldest.ended:
                    break
                self._records.popitem(last=False)
            self._queue.append(rec)
            position = len(self._queue)
            self._wake.notify_all()
        if self.metrics is not None:
            self.metrics.requests.labels(source).inc()
            self.metrics.queue.set(position)
        self.bus.publish("queued", request_id=rec.id, text=text, position=position)
        return rec

    def get(self, request_id: str) -> Optional[RequestRecord]:
        with self._lock:
            return self._records.get(request_id)

    def records(self, limit: int = 50) -> list[RequestRecord]:
        with self._lock:
            return list(self._records.values())[-limit:][::-1]

    def queue_length(self) -> int:
        with self._lock:
            return len(self._queue)

    def cancel(self, request_id: str) -> Optional[RequestRecord]:
        """Cancel a waiting request (it never runs) or the running one (devices halted)."""
        with self._lock:
            rec = self._records.get(request_id)
            if rec is None or rec.ended:
                return rec
            rec.cancel_requested = True
            waiting = rec in self._queue
            if waiting:
                self._queue.remove(rec)
        if waiting:
            self._end(rec, CANCELLED, error="cancelled before it started")
        else:
            self._cancel_running(rec, f"request {rec.id} cancelled")
        return rec

    def _cancel_running(self, rec: RequestRecord, reason: str) -> None:
        executor = self.session.executor
        if executor is None:
            return
        with self._lock:
            if not executor.estop.latched:
                self._cancel_latched = True
        self.bus.publish("cancelling", request_id=rec.id, text=reason)
        executor.emergency_stop(reason, cancel=True)

    # -- the e-stop ------------------------------------------------------------------
    def estop(self, reason: str = "emergency stop (API)", source: str = "api") -> list[str]:
        executor = self.session.executor
        if executor is None:
            raise ServiceClosed("the deployment is not started")
        errors = executor.emergency_stop(reason)  # first: nothing may wait in front of the halt
        with self._lock:
            self._cancel_latched = False  # a real e-stop: it stays latched until a reset
            waiting = list(self._queue)
            self._queue.clear()
        for rec in waiting:
            self._end(rec, CANCELLED, error=f"emergency stop: {reason}")
        if self.metrics is not None:
            self.metrics.estops.labels(source).inc()
        self.bus.publish("estop", text=reason, device_errors=errors, devices=self.device_states())
        log.warning("emergency stop: %s", reason)
        return errors

    def reset_estop(self) -> list[str]:
        executor = self.session.executor
        if executor is None:
            raise ServiceClosed("the deployment is not started")
        with self._lock:
            self._cancel_latched = False
        errors = executor.reset_emergency_stop()
        self.bus.publish("estop_reset", device_errors=errors, devices=self.device_states())
        return errors

    @property
    def estop_latched(self) -> bool:
        executor = self.session.executor
        return bool(executor is not None and executor.estop.latched and not self._cancel_latched)

    # -- the worker ------------------------------------------------------------------
    def _work(self) -> None:
        while True:
            with self._lock:
                while not self._queue and not self._closing:
                    self._wake.wait()
                if self._closing:
                    return
                rec = self._queue.popleft()
                self._current = rec
                rec.status, rec.started = "running", time.time()
            if self.metrics is not None:
                self.metrics.queue.set(self.queue_length())
            try:
                self._run(rec)
            except BaseException as exc:  # the worker must outlive any request
                log.exception("request %s failed", rec.id)
                self._end(rec, "error", error=f"{type(exc).__name__}: {exc}")
            finally:
                with self._lock:
                    self._current = None
                    clear = self._cancel_latched
                    self._cancel_latched = False
                executor = self.session.executor
                if clear and executor is not None and not self._closing:
                    executor.reset_emergency_stop()  # the cancel's latch, not a user's e-stop
                self.prune()

    def _run(self, rec: RequestRecord) -> None:
        from ..trace import new_run_dir

        self.bus.publish("started", request_id=rec.id, text=rec.text)
        run_dir = new_run_dir(rec.text, root=self.runs_root)
        rec.run_dir = str(run_dir)

        def on_step(record: dict[str, Any]) -> None:
            rec.steps.append(record)
            if self.metrics is not None:
                self.metrics.step(record)
            self.bus.publish("step", request_id=rec.id, step=_step_view(rec.id, record))

        self._frames_lock.acquire()
        try:
            result = self.session.handle(rec.text, run_dir=run_dir, on_step=on_step,
                                         config={"service": True, "request_id": rec.id})
        finally:
            self._frames_lock.release()
        outcome = CANCELLED if rec.cancel_requested else result.outcome
        rec.final_report, rec.question = result.final_report, result.question
        self._end(rec, outcome, error=result.error)

    def _end(self, rec: RequestRecord, outcome: str, *, error: Optional[str] = None) -> None:
        rec.status, rec.finished = outcome, time.time()
        if error and not rec.error:
            rec.error = error
        if self.metrics is not None:
            self.metrics.outcomes.labels(outcome).inc()
            if rec.started is not None:
                self.metrics.request_seconds.observe(rec.finished - rec.started)
        self.bus.publish("ended", request_id=rec.id, outcome=outcome, final_report=rec.final_report,
                         question=rec.question, error=rec.error)
        rec.done.set()

    def _on_agent_event(self, event: Any) -> None:
        rec = self._current
        self.bus.publish(f"agent.{event.kind}", request_id=rec.id if rec else None, step_number=event.step_number,
                         text=event.text, data=event.data)

    # -- views -------------------------------------------------------------------------
    def skills(self) -> list[dict[str, Any]]:
        registry = self.session.runtime.registry
        return [dict(s.tool_schema(), plugin=registry.owner(s.name)) for s in registry]

    def device_states(self) -> dict[str, Any]:
        from ..hal.camera import Camera

        out: dict[str, Any] = {}
        runtime = self.session.runtime
        for name, dev in runtime.devices.items():
            entry = self.deployment.devices.get(name)
            item: dict[str, Any] = {"driver": entry.driver if entry else None, "type": type(dev).__name__,
                                    "lifecycle": dev.state.value, "camera": isinstance(dev, Camera),
                                    "error": str(dev.last_error) if dev.last_error else None}
            reader = getattr(dev, "get_state", None) or getattr(dev, "status", None)
            if callable(reader) and dev.state.value in ("active", "inactive"):
                try:
                    state = reader()
                    item["state"] = state.model_dump(mode="json") if hasattr(state, "model_dump") else (
                        state.__dict__ if hasattr(state, "__dict__") else str(state))
                except Exception as exc:  # an unreadable device is shown, not fatal
                    item["state_error"] = f"{type(exc).__name__}: {exc}"
            out[name] = item
        return out

    def iot_devices(self) -> list[dict[str, Any]]:
        out: list[dict[str, Any]] = []
        for key, resource in list(self.session.runtime.resources.items()):
            report = getattr(resource, "device_report", None)
            if callable(report):
                try:
                    out.extend(dict(d, source=key) for d in report())
                except Exception as exc:
                    out.append({"source": key, "error": f"{type(exc).__name__}: {exc}"})
        return out

    def memory_info(self) -> dict[str, Any]:
        memory = self.session.memory
        if memory is None:
            return {}
        last = next((r for r in reversed(self.records(1000)) if r.steps), None)
        tokens = [s.get("memory_tokens") or 0 for s in last.steps] if last else []
        return {"backend": self.deployment.memory.backend, "budget_tokens": memory.budget_tokens,
                "stats": memory.stats(), "last_request_context_tokens": tokens[-1] if tokens else None,
                "reflections": [{"id": r.id, "kind": r.kind.value, "content": r.content,
                                 "category": r.category.value if r.category else None, "scope": r.scope,
                                 "source": r.source, "tokens": r.tokens} for r in memory.reflections()]}

    def delete_reflection(self, reflection_id: int) -> bool:
        memory = self.session.memory
        if memory is None:
            return False
        return bool(memory.forget_reflection(reflection_id))

    def ready(self, *, cached_for: float = 0.0) -> Readiness:
        cached = self._ready_cache
        if cached is not None and time.time() - cached.at < cached_for:
            return cached
        if self._closing:
            from .health import Check

            result = Readiness([Check("service", False, "stopping")])
        else:
            result = readiness(self.session, timeout=self.settings.health_timeout_s,
                               idle=self._current is None, frames_lock=self._frames_lock)
        self._ready_cache = result
        if self.metrics is not None:
            self.metrics.ready.set(1 if result.ok else 0)
        return result

    def prune(self) -> list[Path]:
        with self._lock:
            busy = [r.run_dir for r in self._records.values() if r.run_dir and not r.ended]
        try:
            return prune_runs(self.runs_root, keep=self.settings.keep_runs, max_age_s=self.settings.keep_days * 86400,
                              protect=busy)
        except OSError as exc:
            log.warning("run folder retention failed: %s", exc)
            return []
