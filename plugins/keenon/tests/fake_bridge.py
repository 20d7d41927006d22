"""A stand-in Keenon bridge: a real HTTP server on loopback speaking bridge
protocol v1 and driving a point robot along straight lines at a set speed."""

from __future__ import annotations

import json
import math
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


class FakeRobot:
    def __init__(self, places: dict[str, tuple[float, float]], speed: float = 2.0) -> None:
        self.places = places
        self.speed = speed
        self.x = self.y = 0.0
        self.state, self.location, self.target = "idle", "dock", None
        self._t = time.monotonic()
        self.lock = threading.Lock()

    def tick(self) -> None:
        now = time.monotonic()
        dt, self._t = now - self._t, now
        if self.state != "moving":
            return
        gx, gy = self.places[self.target]
        d = math.hypot(gx - self.x, gy - self.y)
        step = self.speed * dt
        if step >= d:
            self.x, self.y, self.state, self.location = gx, gy, "arrived", self.target
        else:
            self.x += (gx - self.x) * step / d
            self.y += (gy - self.y) * step / d

    def status(self) -> dict:
        return {"state": self.state, "pose": {"x": self.x, "y": self.y, "theta": 0.0},
                "location": self.location, "target": self.target, "message": ""}


class FakeBridge:
    def __init__(self, robot: FakeRobot) -> None:
        self.robot = robot
        r = robot

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:
                pass

            def _send(self, code: int, body: dict) -> None:
                raw = json.dumps(body).encode()
                self.send_response(code)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(raw)))
                self.end_headers()
                self.wfile.write(raw)

            def do_GET(self) -> None:
                with r.lock:
                    r.tick()
                    if self.path == "/v1/status":
                        return self._send(200, r.status())
                    if self.path == "/v1/places":
                        return self._send(200, {"places": {n: {"x": x, "y": y, "theta": 0.0}
                                                           for n, (x, y) in r.places.items()}})
                self._send(404, {"error": "no such path"})

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(length) or b"{}")
                with r.lock:
                    r.tick()
                    if self.path == "/v1/navigate":
                        if body.get("place") not in r.places:
                            return self._send(404, {"error": "unknown place"})
                        r.state, r.target, r.location = "moving", body["place"], None
                        return self._send(202, {"accepted": True})
                    if self.path == "/v1/cancel":
                        was = r.state == "moving"
                        if was:
                            r.state = "cancelled"
                        return self._send(200, {"cancelled": was})
                self._send(404, {"error": "no such path"})

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()
