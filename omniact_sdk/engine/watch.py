"""Asynchronous preemption for one physical call: a watcher thread runs the
monitor on each new set of frames and, on an anomaly, halts the devices at
once (cancel token *and* a direct stop on each device, so a skill that ignores
its token still stops). The executor's waiting thread supervises the watcher:
a check that hangs past ``check_timeout_s`` or frames that stop coming also
halt the devices. A monitor that raises halts them too; the error is reported.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

if TYPE_CHECKING:
    from ..hal.device import Device
    from ..monitors.base import Anomaly, WatchSession
    from ..skills import CancelToken
    from .pump import FramePump

__all__ = ["Halter", "Watcher"]

log = logging.getLogger("omniact.engine.watch")


@dataclass
class HaltRecord:
    reason: str
    wall: float  # time.monotonic() when every device had been told to stop
    clock: Optional[float]  # the executor's clock (sim time) at that moment
    errors: list[str] = field(default_factory=list)


class Halter:
    """Stops a call once: sets its cancel token, then ``stop()``/``cancel()``
    on each device. Safe from any thread; later calls return the first record."""

    def __init__(self, token: "CancelToken", devices: Sequence["Device"], clock: Optional[Callable[[], float]],
                 *, latch: bool = True) -> None:
        self.token = token
        self.devices = list(devices)
        self.clock = clock
        self.latch = latch
        self._lock = threading.Lock()
        self.record: Optional[HaltRecord] = None
        self.deactivated: list["Device"] = []
        self._closed = False

    def close(self) -> None:
        """The call is over: a late halt (a watcher check that was still running)
        must neither stop nor deactivate the devices the next call will use."""
        with self._lock:
            self._closed = True

    def halt(self, reason: str) -> HaltRecord:
        with self._lock:
            if self.record is not None:
                return self.record
            if self._closed:
                return HaltRecord(f"ignored after the call ended: {reason}", time.monotonic(), None)
            self.token.cancel(reason)
            errors = halt_devices(self.devices)
            clock = None
            if self.latch:
                # Inactive devices refuse commands: a skill that ignores its token cannot move them again.
                for dev in self.devices:
                    if getattr(dev, "is_active", False):
                        try:
                            dev.deactivate()  # type: ignore[attr-defined]
                            self.deactivated.append(dev)
                        except Exception as exc:
                            errors.append(f"{getattr(dev, 'name', dev)}: deactivate: {exc}")
            if self.clock is not None:
                try:
                    clock = float(self.clock())
                except Exception as exc:
                    errors.append(f"clock: {exc}")
            self.record = HaltRecord(reason, time.monotonic(), clock, errors)
            return self.record

    @property
    def halted(self) -> bool:
        return self.record is not None

    def restore(self) -> list[str]:
        """Re-activate the devices the halt deactivated (once the skill has returned)."""
        errors = []
        for dev in self.deactivated:
            try:
                dev.activate()  # type: ignore[attr-defined]
            except Exception as exc:
                errors.append(f"{getattr(dev, 'name', dev)}: activate: {exc}")
        self.deactivated = []
        return errors


def halt_devices(devices: Sequence["Device"]) -> list[str]:
    """Tell every device to stop now; collect (never raise) what failed."""
    errors = []
    for dev in devices:
        stop = getattr(dev, "stop", None) or getattr(dev, "cancel", None)
        if stop is None:
            continue
        try:
            stop()
        except Exception as exc:
            errors.append(f"{getattr(dev, 'name', dev)}: {type(exc).__name__}: {exc}")
    return errors


class Watcher:
    """Runs ``session.check`` on every new frame set from ``pump``."""

    def __init__(self, session: "WatchSession", pump: "FramePump", halter: Halter, *, frame_timeout_s: float,
                 name: str = "") -> None:
        self.session = session
        self.pump = pump
        self.halter = halter
        self.frame_timeout_s = frame_timeout_s
        self.anomaly: Optional["Anomaly"] = None
        self.detected_at: Optional[float] = None  # time.monotonic() when the check returned the anomaly
        self.error: Optional[str] = None  # the monitor failed (raised, hung, or had no frames)
        self.check_started: Optional[float] = None
        self.check_ms: list[float] = []
        self.checks = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"omniact-watch-{name}", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=0.5)

    def fail(self, message: str) -> None:
        """Report a monitor failure and halt (from the watcher or its supervisor)."""
        if self.error is None and self.anomaly is None:
            self.error = message
        self.halter.halt(f"monitor failure: {message}")

    def _run(self) -> None:
        generation, _ = self.pump.latest()
        last_new = time.monotonic()
        while not self._stop.is_set() and not self.halter.halted:
            gen, frames = self.pump.wait_newer(generation, timeout=min(0.1, self.frame_timeout_s))
            if self._stop.is_set() or self.halter.halted:
                return
            if gen == generation:
                if time.monotonic() - last_new > self.frame_timeout_s:
                    self.fail(f"no camera frames for {self.frame_timeout_s:g} s "
                              f"({'; '.join(dict.fromkeys(self.pump.errors)) or 'the cameras returned nothing'})")
                    return
                continue
            generation, last_new = gen, time.monotonic()
            self.check_started = time.perf_counter()
            try:
                anomaly = self.session.check(frames)
            except Exception as exc:
                self.check_started = None
                log.warning("monitor check raised: %s", exc, exc_info=True)
                self.fail(f"the monitor raised {type(exc).__name__}: {exc}")
                return
            self.check_ms.append((time.perf_counter() - self.check_started) * 1000)
            self.check_started = None
            self.checks += 1
            if anomaly is not None:
                self.detected_at = time.monotonic()
                self.anomaly = anomaly
                self.halter.halt(f"{anomaly.kind}: {anomaly.message}")
                return

    def stuck_for(self) -> float:
        """Seconds the current check has been running (0 when none is)."""
        started = self.check_started
        return 0.0 if started is None else time.perf_counter() - started

    def summary(self) -> dict[str, Any]:
        ms = sorted(self.check_ms)
        return {"checks": self.checks, "check_ms_median": round(ms[len(ms) // 2], 3) if ms else None,
                "check_ms_max": round(ms[-1], 3) if ms else None}
