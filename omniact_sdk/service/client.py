"""A small standard-library client of ``omniact serve`` (scripts, tests, the soak benchmark).

    client = ServiceClient("http://127.0.0.1:8420", token=None)
    status, body = client.call("POST", "/v1/requests?wait=60", {"text": "what time is it?"})
"""

from __future__ import annotations

import http.client
import json
from typing import Any, Optional
from urllib.parse import urlparse

__all__ = ["ServiceClient"]


class ServiceClient:
    """JSON calls, one connection each. (Measured on loopback: a call on a
    kept-alive connection to uvicorn's h11 server took about 40 ms more, the
    delayed-ACK wait; a fresh connection takes about 3 ms.)"""

    def __init__(self, url: str, *, token: Optional[str] = None, timeout: float = 60.0) -> None:
        u = urlparse(url)
        if u.scheme != "http" or not u.hostname:
            raise ValueError(f"expected http://HOST:PORT, got {url!r}")
        self.host, self.port, self.timeout = u.hostname, u.port or 80, timeout
        self.headers = {"Authorization": f"Bearer {token}"} if token else {}

    def call(self, method: str, path: str, body: Any = None, *, headers: Optional[dict[str, str]] = None
             ) -> tuple[int, Any]:
        """(status, parsed JSON body, or the raw bytes of a non-JSON one)."""
        data = json.dumps(body).encode() if body is not None else None
        hdrs = {**self.headers, **({"Content-Type": "application/json"} if data is not None else {}),
                "Connection": "close", **(headers or {})}
        conn = http.client.HTTPConnection(self.host, self.port, timeout=self.timeout)
        try:
            conn.request(method, path, body=data, headers=hdrs)
            resp = conn.getresponse()
            raw = resp.read()
        finally:
            conn.close()
        kind = resp.getheader("Content-Type", "")
        return resp.status, json.loads(raw) if raw and kind.startswith("application/json") else raw
