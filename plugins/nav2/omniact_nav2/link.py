"""The transport to ROS 2: rosbridge v2 over a websocket through roslibpy.

This is the extension point for a second transport: an ``rclpy`` link (a node
with an ``ActionClient`` for NavigateToPose and two subscriptions) would offer
the same five methods; none is bundled yet (docs/nav2.md).
"""

from __future__ import annotations

import logging
import threading
from typing import Any, Callable

from omniact_sdk.errors import MissingExtraError
from omniact_sdk.hal import DeviceNotConnectedError

log = logging.getLogger("omniact.nav2")

__all__ = ["RosbridgeLink"]


def _roslibpy() -> Any:
    try:
        import roslibpy
    except ImportError:
        raise MissingExtraError("roslibpy", "omniact-nav2", "rosbridge") from None
    if not hasattr(roslibpy, "ActionClient"):  # ROS 2 actions arrived in roslibpy 2.0
        raise MissingExtraError("roslibpy>=2.1 (ROS 2 actions)", "omniact-nav2", "rosbridge")
    return roslibpy


class RosbridgeLink:
    """One rosbridge connection. ``on_ready`` runs on every (re)connection after
    the first, ``on_close`` on every drop; both on roslibpy's event thread.
    roslibpy reconnects by itself with backoff (here 0.2 s up to ``max_backoff``)."""

    def __init__(self, url: str, *, connect_timeout: float, on_ready: Callable[[], None],
                 on_close: Callable[[], None], max_backoff: float = 2.0) -> None:
        self.url = url
        self.connect_timeout = connect_timeout
        self._on_ready = on_ready
        self._on_close = on_close
        self.max_backoff = max_backoff
        self.ros: Any = None
        self._closed = threading.Event()
        self._first = True

    @property
    def connected(self) -> bool:
        return self.ros is not None and bool(self.ros.is_connected)

    def connect(self) -> None:
        roslibpy = _roslibpy()
        from roslibpy.core import RosTimeoutError

        self._closed.clear()
        self._first = True
        # The asyncio transport: the twisted reactor cannot restart, asyncio loops can.
        ros = roslibpy.Ros(self.url, transport="asyncio")
        ros.factory.initialDelay = 0.2
        ros.factory.maxDelay = self.max_backoff
        ros.on("ready", lambda proto: self._ready(ros))
        ros.on("close", self._close)
        self.ros = ros
        try:
            ros.run(timeout=self.connect_timeout)
        except RosTimeoutError:
            self.close()
            raise DeviceNotConnectedError(f"rosbridge at {self.url}: no connection in {self.connect_timeout:.1f} s; "
                                          "is rosbridge_server running (ros2 launch rosbridge_server "
                                          "rosbridge_websocket_launch.xml)?") from None

    def _ready(self, ros: Any) -> None:
        if self._closed.is_set():  # a reconnect that raced close(): drop it
            ros.close()
            return
        if self._first:
            self._first = False
            return
        log.info("rosbridge at %s: connected again", self.url)
        self._on_ready()

    def _close(self, _proto: Any) -> None:
        if not self._closed.is_set():
            log.warning("rosbridge at %s: connection lost", self.url)
            self._on_close()

    def close(self) -> None:
        self._closed.set()
        ros, self.ros = self.ros, None
        if ros is None:
            return
        ros.factory.maxRetries = 0  # stop reconnecting
        try:
            if ros.is_connected:
                ros.close(timeout=2)
        except Exception:  # noqa: BLE001 - closing a dead link must not raise
            log.debug("rosbridge close failed", exc_info=True)

    # -- what the driver uses ----------------------------------------------------------
    def _need(self) -> Any:
        if self.ros is None:
            raise DeviceNotConnectedError(f"rosbridge at {self.url}: not connected")
        return self.ros

    def topic(self, name: str, msg_type: str, **kw: Any) -> Any:
        return _roslibpy().Topic(self._need(), name, msg_type, **kw)

    def action(self, name: str, action_type: str) -> Any:
        return _roslibpy().ActionClient(self._need(), name, action_type)

    def service(self, name: str, srv_type: str) -> Any:
        return _roslibpy().Service(self._need(), name, srv_type)

    def message(self, values: dict[str, Any]) -> Any:
        return _roslibpy().Message(values)

    def goal(self, values: dict[str, Any]) -> Any:
        return _roslibpy().Goal(values)

    def request(self, values: dict[str, Any]) -> Any:
        return _roslibpy().ServiceRequest(values)
