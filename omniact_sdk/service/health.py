"""Readiness of a running deployment (``/readyz``): liveness only says the
process answers; readiness says a request sent now could be carried out.

Checks, each bounded by ``timeout``:

- every HAL device is out of the error state (and not finalized);
- every shared resource with a ``health(timeout)`` method answers None (the
  MQTT hub does a broker round trip: a frozen broker keeps its TCP connection
  but answers nothing, which ``connected`` alone does not see);
- with a monitor, at least one camera gives a frame (a blind monitor would
  refuse or halt every physical call).
- the e-stop is not latched (requests would be refused).
"""

from __future__ import annotations

import concurrent.futures as cf
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Optional

if TYPE_CHECKING:
    from ..session import Session

__all__ = ["Check", "Readiness", "readiness"]


@dataclass
class Check:
    name: str
    ok: bool
    detail: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "ok": self.ok, "detail": self.detail}


@dataclass
class Readiness:
    checks: list[Check] = field(default_factory=list)
    at: float = field(default_factory=time.time)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    def as_dict(self) -> dict[str, Any]:
        return {"ready": self.ok, "at": self.at, "checks": [c.as_dict() for c in self.checks]}


def _bounded(fn: Callable[[], Optional[str]], timeout: float) -> Optional[str]:
    """``fn()`` in a daemon thread; a probe that hangs is itself the answer."""
    pool = cf.ThreadPoolExecutor(max_workers=1, thread_name_prefix="omniact-health")
    try:
        future = pool.submit(fn)
        try:
            return future.result(timeout=timeout + 0.5)
        except cf.TimeoutError:
            return f"no answer within {timeout + 0.5:g} s"
        except Exception as exc:  # a probe that raises is not healthy
            return f"{type(exc).__name__}: {exc}"
    finally:
        pool.shutdown(wait=False)


def readiness(session: "Session", *, timeout: float, idle: bool, frames_lock: threading.Lock) -> Readiness:
    """The readiness of ``session``'s deployment. ``idle``: no request runs, so a
    camera may be read here (while one runs, the executor's frame pump reads them)."""
    from ..hal.camera import Camera
    from ..hal.device import LifecycleState

    runtime, executor = session.runtime, session.executor
    out = Readiness()
    bad = [f"{name}: {dev.state.value}" + (f" ({dev.last_error})" if getattr(dev, "last_error", None) else "")
           for name, dev in runtime.devices.items()
           if dev.state in (LifecycleState.ERROR, LifecycleState.FINALIZED, LifecycleState.UNCONFIGURED)]
    out.checks.append(Check("devices", not bad, "; ".join(bad) or f"{len(runtime.devices)} device(s) usable"))
    for key, resource in list(runtime.resources.items()):
        probe = getattr(resource, "health", None)
        if callable(probe):
            problem = _bounded(lambda: probe(timeout), timeout)
            out.checks.append(Check(key, problem is None, problem or "answers"))
    if session.monitored and executor is not None:
        cameras = executor.pump.cameras
        if not cameras:
            out.checks.append(Check("monitor", False, "the monitor has no camera to watch with"))
        elif idle and frames_lock.acquire(blocking=False):
            try:
                frames = _bounded(lambda: None if executor.pump.capture() else
                                  ("no camera gave a frame: " + "; ".join(executor.pump.errors[-3:])), timeout)
            finally:
                frames_lock.release()
            out.checks.append(Check("monitor", frames is None, frames or f"sees through {len(cameras)} camera(s)"))
        else:  # a request is running: judge by the pump's last good read
            last = executor.pump.last_ok
            age = None if last is None else time.monotonic() - last
            fresh = age is not None and age < max(3.0, executor.config.frame_timeout_s * 2)
            out.checks.append(Check("monitor", fresh, f"last frame {age:.1f} s ago" if age is not None
                                    else "no frame yet"))
    if executor is not None and executor.estop.latched:
        out.checks.append(Check("estop", False, f"latched: {executor.estop.reason}"))
    return out
