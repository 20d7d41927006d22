"""SIGTERM and SIGINT end a run the way an emergency stop does.

The first signal triggers the executor's emergency stop (every moving device
halted and deactivated, every running call reported CANCELLED and barred from
acting), so the agent loop ends with outcome ``estop`` and writes its record:
``run.json`` finished, ``steps.jsonl`` with the interrupted step, the memory
events stored. A second signal of the same kind while that is under way acts
as the default would (SIGINT raises KeyboardInterrupt, SIGTERM ends the
process), for a user who really wants out.
"""

from __future__ import annotations

import logging
import signal
import threading
from types import FrameType
from typing import Any, Callable, Iterator, Optional
from contextlib import contextmanager

__all__ = ["SignalStop", "stop_on_signals"]

log = logging.getLogger("omniact.signals")

_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class SignalStop:
    """What :func:`stop_on_signals` saw: the first signal's number, or None."""

    def __init__(self, stop: Callable[[str], Any]) -> None:
        self._stop = stop
        self.signum: Optional[int] = None

    @property
    def exit_code(self) -> Optional[int]:
        """128 + the signal number, as a shell reports a process ended by it."""
        return None if self.signum is None else 128 + self.signum

    def handle(self, signum: int, frame: Optional[FrameType]) -> None:
        if self.signum is not None:  # the second one: the default behaviour
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            signal.signal(signum, signal.SIG_DFL)
            signal.raise_signal(signum)
            return
        self.signum = signum
        name = signal.Signals(signum).name
        log.warning("%s received: emergency stop, finishing the run record", name)
        # Not here: the handler runs between two bytecodes of the main thread, which may
        # hold a lock the stop needs (the executor's); a thread of its own never deadlocks.
        threading.Thread(target=self._stop_now, args=(f"{name} received",), name="omniact-signal-stop",
                         daemon=True).start()

    def _stop_now(self, reason: str) -> None:
        try:
            self._stop(reason)
        except Exception:  # the stop must not be lost to a device error
            log.exception("emergency stop (%s) failed", reason)


@contextmanager
def stop_on_signals(stop: Callable[[str], Any]) -> Iterator[SignalStop]:
    """While inside, SIGTERM and SIGINT call ``stop(reason)`` (an executor's
    ``emergency_stop``) instead of ending the process. Main thread only; in
    another thread it installs nothing."""
    state = SignalStop(stop)
    if threading.current_thread() is not threading.main_thread():
        yield state
        return
    previous = {s: signal.signal(s, state.handle) for s in _SIGNALS}
    try:
        yield state
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
