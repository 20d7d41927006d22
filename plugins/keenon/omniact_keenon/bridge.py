"""The client side of the Keenon bridge protocol (version 2), JSON over HTTP/1.1.

Keenon's robot SDK is not public and runs on the robot's own controller, so the
driver speaks this small protocol to a bridge that a Keenon partner writes
beside the vendor SDK (docs/keenon.md has the spec, ``bridge_v2.schema.json``
the bodies, :mod:`omniact_keenon.reference_bridge` a skeleton to fill in).

    GET  /v2/info                -> {"protocol": 2, "robot": str, "max_speed": {"min", "max"} | null}
    GET  /v2/places              -> {"places": {name: {"x", "y", "theta"}}}
    GET  /v2/status              -> {"protocol": 2, "mode", "goal": {"id", "place", "state", "fault", ...} | null,
                                     "pose", "location", "battery": {"percent", "charging"}, "localized", "message"}
    POST /v2/goals               {"id", "place", "max_speed"} -> 202; 404 unknown_place; 409 busy/estop/...;
                                 422 max_speed_unsupported
    POST /v2/goals/{id}/cancel   -> 200 {"id", "cancelled": bool}; 404 unknown_goal
    POST /v2/stop                -> 200 {"stopped": bool}: stop any task, even one from before a restart
"""

from __future__ import annotations

import http.client
import json
import threading
from typing import Any, Optional
from urllib.parse import quote, urlsplit

from omniact_sdk.hal import DeviceNotConnectedError, DeviceTimeoutError

PROTOCOL = 2
PROTOCOL_PREFIX = "/v2"
MAX_BODY = 1 << 20

__all__ = ["BridgeClient", "BridgeError", "PROTOCOL", "PROTOCOL_PREFIX", "goal_path"]


def goal_path(goal_id: str, action: str = "") -> str:
    return f"/goals/{quote(goal_id, safe='')}" + (f"/{action}" if action else "")


class BridgeError(Exception):
    """The bridge answered, but not with success."""

    def __init__(self, status: int, body: Any) -> None:
        super().__init__(f"bridge answered HTTP {status}: {body}")
        self.status = status
        self.body = body

    @property
    def reason(self) -> str:
        """The protocol's error word (``busy``, ``estop``, ...), '' if none."""
        return str(self.body.get("error", "")) if isinstance(self.body, dict) else ""


class BridgeClient:
    """A blocking client over one persistent HTTP/1.1 connection (reopened once
    when the bridge closed an idle one), with a per-request timeout. Thread-safe:
    a cancel from another thread waits for the poll in flight."""

    def __init__(self, base_url: str, timeout: float) -> None:
        parts = urlsplit(base_url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(f"bridge URL must be http(s)://host[:port], got {base_url!r}")
        self.scheme = parts.scheme
        self.host = parts.hostname
        self.port = parts.port or (443 if parts.scheme == "https" else 80)
        self.timeout = timeout
        self._conn: Optional[http.client.HTTPConnection] = None
        self._lock = threading.Lock()
        #: Counters for benchmarks and tests: TCP connections opened, requests sent.
        self.connections = 0
        self.requests = 0

    def _connection(self) -> http.client.HTTPConnection:
        if self._conn is None:
            cls = http.client.HTTPSConnection if self.scheme == "https" else http.client.HTTPConnection
            self._conn = cls(self.host, self.port, timeout=self.timeout)
            self.connections += 1
        return self._conn

    def close(self) -> None:
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    def request(self, method: str, path: str, body: Optional[dict[str, Any]] = None) -> tuple[int, Any]:
        payload = None if body is None else json.dumps(body).encode()
        headers = {"Accept": "application/json", "Connection": "keep-alive"}
        if payload is not None:
            headers["Content-Type"] = "application/json"
        where = f"Keenon bridge {self.host}:{self.port}"
        with self._lock:
            for attempt in (0, 1):
                fresh = self._conn is None
                conn = self._connection()
                try:
                    self.requests += 1
                    conn.request(method, PROTOCOL_PREFIX + path, body=payload, headers=headers)
                    resp = conn.getresponse()
                    raw = resp.read(MAX_BODY + 1)
                    if resp.will_close:
                        self._drop()
                    break
                except TimeoutError:
                    self._drop()
                    raise DeviceTimeoutError(f"{where}: no answer to {method} {path} in {self.timeout:.1f} s") from None
                except (http.client.RemoteDisconnected, BrokenPipeError, ConnectionResetError) as exc:
                    # A kept-alive connection the bridge closed while idle: retry once on a new one.
                    self._drop()
                    if fresh or attempt:
                        raise DeviceNotConnectedError(f"{where}: {exc}") from None
                except (OSError, http.client.HTTPException) as exc:
                    self._drop()
                    raise DeviceNotConnectedError(f"{where}: {exc}") from None
        if len(raw) > MAX_BODY:
            raise DeviceNotConnectedError(f"{where}: answer to {path} is larger than {MAX_BODY} bytes")
        try:
            data = json.loads(raw or b"null")
        except ValueError:
            raise DeviceNotConnectedError(f"{where}: {method} {path} did not answer JSON") from None
        return resp.status, data

    def _drop(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def get(self, path: str) -> Any:
        status, data = self.request("GET", path)
        if status != 200:
            raise BridgeError(status, data)
        return data

    def post(self, path: str, body: Optional[dict[str, Any]] = None) -> tuple[int, Any]:
        return self.request("POST", path, body or {})
