"""A small OpenAI-compatible chat-completions server for tests, run as its own
process on loopback. It answers from a script of canned replies that the test
posts to ``/_script``; it records every request (``GET /_requests``).

Each scripted reply: ``{"content": str, "status": 200, "delay": 0.0,
"usage": {...}, "headers": {...}, "finish_reason": "stop"}``. When the script is empty it answers the
``default`` reply (or HTTP 500 if there is none). Usage: ``python
canned_server.py`` prints ``PORT <n>`` once listening.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

_lock = threading.Lock()
_script: list[dict] = []
_default: dict | None = None
_requests: list[dict] = []


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def log_message(self, *args: object) -> None:  # keep test output clean
        pass

    def _send(self, status: int, body: object, headers: dict | None = None, ctype: str = "application/json") -> None:
        data = body if isinstance(body, bytes) else json.dumps(body).encode()
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(data)))
        for k, v in (headers or {}).items():
            self.send_header(k, str(v))
        self.end_headers()
        try:
            self.wfile.write(data)
        except (BrokenPipeError, ConnectionResetError):
            pass

    def _body(self) -> dict:
        length = int(self.headers.get("Content-Length") or 0)
        return json.loads(self.rfile.read(length) or b"{}")

    def do_GET(self) -> None:
        if self.path == "/_requests":
            with _lock:
                self._send(200, list(_requests))
        elif self.path in ("/health", "/v1/models"):
            self._send(200, {"object": "list", "data": [{"id": "canned"}]})
        else:
            self._send(404, {"error": "not found"})

    def do_POST(self) -> None:
        global _default
        body = self._body()
        if self.path == "/_script":
            with _lock:
                _script[:] = list(body.get("replies", []))
                _default = body.get("default")
                _requests.clear()
            self._send(200, {"ok": True})
            return
        if self.path != "/v1/chat/completions":
            self._send(404, {"error": {"message": f"no route {self.path}"}})
            return
        with _lock:
            _requests.append({"body": body, "headers": dict(self.headers)})
            reply = _script.pop(0) if _script else _default
        if reply is None:
            self._send(500, {"error": {"message": "canned server: script exhausted"}})
            return
        time.sleep(float(reply.get("delay", 0)))
        status = int(reply.get("status", 200))
        if status != 200:
            self._send(status, {"error": {"message": reply.get("content", "error")}}, reply.get("headers"))
            return
        usage = reply.get("usage") or {"prompt_tokens": 100, "completion_tokens": 20, "total_tokens": 120}
        if body.get("stream"):
            self._stream(reply["content"], usage)
            return
        self._send(200, {
            "id": "chatcmpl-canned", "object": "chat.completion", "model": body.get("model", "canned"),
            "choices": [{"index": 0, "finish_reason": reply.get("finish_reason", "stop"),
                         "message": {"role": "assistant", "content": reply["content"]}}],
            "usage": usage,
        }, reply.get("headers"))

    def _stream(self, content: str, usage: dict) -> None:
        pieces = [content[i:i + 7] for i in range(0, len(content), 7)]
        events = [{"choices": [{"index": 0, "delta": {"content": p}, "finish_reason": None}]} for p in pieces]
        events.append({"choices": [{"index": 0, "delta": {}, "finish_reason": "stop"}]})
        events.append({"choices": [], "usage": usage})
        data = "".join(f"data: {json.dumps(e)}\n\n" for e in events) + "data: [DONE]\n\n"
        self._send(200, data.encode(), ctype="text/event-stream")


def main() -> None:
    server = ThreadingHTTPServer(("127.0.0.1", int(sys.argv[1]) if len(sys.argv) > 1 else 0), Handler)
    server.daemon_threads = True
    print(f"PORT {server.server_address[1]}", flush=True)
    server.serve_forever()


if __name__ == "__main__":
    main()
