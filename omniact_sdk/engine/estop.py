"""The emergency-stop latch. Triggering it halts every device (the executor
does that); while it is latched, physical calls are refused."""

from __future__ import annotations

import threading
import time
from typing import Optional

__all__ = ["EmergencyStop"]


class EmergencyStop:
    """A thread-safe latch: ``trigger`` from any thread, ``reset`` to clear."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._latched = False
        self.reason = ""
        self.at: Optional[float] = None  # time.monotonic() when it latched
        # True while the latch only serves a caller's cancel (the service clears it when the request
        # ends): calls it stops are CANCELLED, not REJECTED as under an operator's e-stop.
        self.for_cancel = False

    def trigger(self, reason: str = "emergency stop", *, cancel: bool = False) -> bool:
        """Latch; True if this call latched it (False if it already was).

        A real e-stop over a cancel's latch takes it over: from then on it is an e-stop."""
        with self._lock:
            if self._latched:
                if not cancel:
                    self.for_cancel = False
                return False
            self._latched, self.reason, self.at, self.for_cancel = True, reason, time.monotonic(), cancel
            return True

    def reset(self) -> None:
        with self._lock:
            self._latched, self.reason, self.at, self.for_cancel = False, "", None, False

    @property
    def latched(self) -> bool:
        return self._latched
