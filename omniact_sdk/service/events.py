"""The service's event bus: every agent event, step record and service event
gets a sequence number, is kept in a ring (for ``Last-Event-ID`` replay) and is
handed to each subscriber's asyncio queue from whatever thread published it."""

from __future__ import annotations

import asyncio
import itertools
import threading
import time
from collections import deque
from typing import Any, Optional

__all__ = ["EventBus"]


class EventBus:
    def __init__(self, keep: int = 1000, per_subscriber: int = 2000) -> None:
        self._lock = threading.Lock()
        self._ring: deque[dict[str, Any]] = deque(maxlen=keep)
        self._seq = itertools.count(1)
        self._subs: dict[int, tuple[asyncio.AbstractEventLoop, "asyncio.Queue[dict[str, Any]]"]] = {}
        self._ids = itertools.count(1)
        self.per_subscriber = per_subscriber
        self.dropped = 0  # events a slow subscriber did not get (its queue was full)

    def publish(self, kind: str, **data: Any) -> dict[str, Any]:
        with self._lock:
            event = {"seq": next(self._seq), "t": time.time(), "kind": kind, **data}
            self._ring.append(event)
            subs = list(self._subs.values())
        for loop, queue in subs:
            try:
                loop.call_soon_threadsafe(self._offer, queue, event)
            except RuntimeError:  # that loop has closed
                pass
        return event

    def _offer(self, queue: "asyncio.Queue[dict[str, Any]]", event: dict[str, Any]) -> None:
        try:
            queue.put_nowait(event)
        except asyncio.QueueFull:
            self.dropped += 1

    def subscribe(self, after: Optional[int] = None) -> tuple[int, "asyncio.Queue[dict[str, Any]]"]:
        """From a running event loop: a queue of every event from now on, after
        the ring's events newer than ``after`` (a reconnecting ``Last-Event-ID``)."""
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue[dict[str, Any]] = asyncio.Queue(self.per_subscriber)
        with self._lock:
            if after is not None:
                for event in self._ring:
                    if event["seq"] > after:
                        queue.put_nowait(event)
            sub = next(self._ids)
            self._subs[sub] = (loop, queue)
        return sub, queue

    def unsubscribe(self, sub: int) -> None:
        with self._lock:
            self._subs.pop(sub, None)

    def recent(self, after: int = 0, limit: int = 500) -> list[dict[str, Any]]:
        with self._lock:
            return [e for e in self._ring if e["seq"] > after][-limit:]

    @property
    def subscribers(self) -> int:
        with self._lock:
            return len(self._subs)
