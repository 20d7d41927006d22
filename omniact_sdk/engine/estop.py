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

    def trigger(self, reason: str = "emergency stop") -> bool:
        """Latch; True if this call latched it (False if it already was)."""
        with self._lock:
            if self._latched:
                return False
            self._latched, self.reason, self.at = True, reason, time.monotonic()
            return True

    def reset(self) -> None:
        with self._lock:
            self._latched, self.reason, self.at = False, "", None

    @property
    def latched(self) -> bool:
        return self._latched
