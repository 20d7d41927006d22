"""The Keenon bridge protocol (version 1), JSON over HTTP.

Keenon's robot SDK is not public and runs on the robot's own controller, so the
driver speaks this small protocol to a bridge process beside it; the bridge maps
it onto the vendor calls. Every body is JSON.

    GET  /v1/status    -> {"state": "idle|moving|arrived|cancelled|blocked|failed",
                           "pose": {"x": m, "y": m, "theta": rad},
                           "location": name|null, "target": name|null, "message": str}
    GET  /v1/places    -> {"places": {name: {"x": m, "y": m, "theta": rad}, ...}}
    POST /v1/navigate  {"place": name}  -> 202 {"accepted": true}; 404 unknown place; 409 busy
    POST /v1/cancel    -> 200 {"cancelled": true|false}
"""

from __future__ import annotations

import http.client
import json
from typing import Any, Optional
from urllib.parse import urlsplit

from omniact_sdk.hal import DeviceNotConnectedError, DeviceTimeoutError

PROTOCOL_PREFIX = "/v1"
MAX_BODY = 1 << 20


class BridgeError(Exception):
    """The bridge answered, but not with success."""

    def __init__(self, status: int, body: Any) -> None:
        super().__init__(f"bridge answered HTTP {status}: {body}")
        self.status = status
        self.body = body


class BridgeClient:
    """A blocking client with per-request timeouts; one connection per request
    (the bridge is on the robot's LAN, requests are rare)."""

    def __init__(self, base_url: str, timeout: float) -> None:
        parts = urlsplit(base_url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(f"bridge URL must be http(s)://host[:port], got {base_url!r}")
        self.scheme = parts.scheme
        self.host = parts.hostname
        self.port = parts.port or (443 if parts.scheme == "https" else 80)
        self.timeout = timeout

    def request(self, method: str, path: str, body: Optional[dict[str, Any]] = None) -> tuple[int, Any]:
        cls = http.client.HTTPSConnection if self.scheme == "https" else http.client.HTTPConnection
        conn = cls(self.host, self.port, timeout=self.timeout)
        payload = None if body is None else json.dumps(body).encode()
        headers = {"Accept": "application/json"}
        if payload is not None:
            headers["Content-Type"] = "application/json"
        try:
            conn.request(method, PROTOCOL_PREFIX + path, body=payload, headers=headers)
            resp = conn.getresponse()
            raw = resp.read(MAX_BODY + 1)
        except TimeoutError:
            raise DeviceTimeoutError(f"Keenon bridge {self.host}:{self.port}: no answer to {method} {path}") from None
        except OSError as exc:
            raise DeviceNotConnectedError(f"Keenon bridge {self.host}:{self.port}: {exc}") from None
        finally:
            conn.close()
        if len(raw) > MAX_BODY:
            raise DeviceNotConnectedError(f"Keenon bridge: answer to {path} is larger than {MAX_BODY} bytes")
        try:
            data = json.loads(raw or b"null")
        except ValueError:
            raise DeviceNotConnectedError(f"Keenon bridge: {method} {path} did not answer JSON") from None
        return resp.status, data

    def get(self, path: str) -> Any:
        status, data = self.request("GET", path)
        if status != 200:
            raise BridgeError(status, data)
        return data

    def post(self, path: str, body: Optional[dict[str, Any]] = None) -> tuple[int, Any]:
        return self.request("POST", path, body or {})
