"""A canned OpenAI-compatible vision endpoint, run as its own process on
loopback. The request's ``model`` picks the answer: ``good`` (a valid verdict),
``fenced`` (the verdict in a code fence), ``bad`` (not JSON), ``wrong`` (JSON
that breaks the schema), ``slow`` (answers after 5 s). ``GET /last`` returns
the last request body. Prints ``PORT <n>`` once listening."""

from __future__ import annotations

import json
import sys
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

VERDICT = {
    "observed_changes": ["the orange pillbox is gone from the tray", "an orange box now lies in the basket"],
    "objects_moved_or_removed": [{"object": "orange pillbox", "from": "tray", "to": "basket",
                                  "evidence": "orange box visible inside the basket in the AFTER image"}],
    "objects_remaining": ["blue bottle: in the tray"],
    "gripper_or_arm_state": "open, above the basket",
    "scene_change_notes": [],
    "action_context_used": False,
    "contradicts_requested_action": False,
    "state_update": "The pillbox moved from the tray into the basket; the bottle is still in the tray.",
    "confidence": "high",
}
ANSWERS = {
    "good": json.dumps(VERDICT),
    "fenced": "```json\n" + json.dumps(VERDICT) + "\n```",
    "bad": "The pillbox seems to have moved, I think.",
    "wrong": json.dumps({"observed_changes": 3, "confidence": "very"}),
}
last: dict = {}


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def log_message(self, *args: object) -> None:
        pass

    def _send(self, body: object) -> None:
        data = json.dumps(body).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        try:
            self.wfile.write(data)
        except (BrokenPipeError, ConnectionResetError):
            pass

    def do_GET(self) -> None:
        self._send(last)

    def do_POST(self) -> None:
        body = json.loads(self.rfile.read(int(self.headers.get("Content-Length") or 0)) or b"{}")
        last.clear()
        last.update(body)
        model = body.get("model", "good")
        if model == "slow":
            time.sleep(5.0)
        text = ANSWERS.get(model, ANSWERS["good"])
        self._send({"id": "x", "object": "chat.completion", "model": model,
                    "choices": [{"index": 0, "finish_reason": "stop", "message": {"role": "assistant", "content": text}}],
                    "usage": {"prompt_tokens": 900, "completion_tokens": 120, "total_tokens": 1020}})


if __name__ == "__main__":
    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    server.daemon_threads = True
    print(f"PORT {server.server_address[1]}", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        sys.exit(0)
