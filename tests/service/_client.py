"""A small HTTP client for the service tests: a real ``omniact serve`` process
on a loopback port, spoken to with the standard library (JSON calls and the
server-sent event stream)."""

from __future__ import annotations

import http.client
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Optional
from urllib.parse import urlparse

from omniact_sdk.service.client import ServiceClient

ROOT = Path(__file__).resolve().parents[2]
EMBEDDED = ROOT / "plugins" / "bench" / "omniact_bench" / "deployments" / "embedded.toml"


def deployment_file(folder: Path, *, mqtt_url: Optional[str] = None, extra: str = "") -> Path:
    """The embedded default deployment, with its memory in ``folder`` and, if
    given, a real broker instead of the in-process one."""
    text = EMBEDDED.read_text()
    if mqtt_url:
        text = text.replace("embedded_port = 0         # no url: an in-process broker on a free loopback port",
                            f'url = "{mqtt_url}"')
        assert mqtt_url in text
    text = text.replace('budget_tokens = 4000', f'budget_tokens = 4000\noptions = {{ path = "{folder / "memory.db"}" }}')
    path = folder / "deployment.toml"
    path.write_text(text + "\n" + extra)
    return path


class Served:
    """``omniact serve`` as a child process; ``url`` once it announced itself."""

    def __init__(self, config: Path, runs: Path, *args: str, env: Optional[dict[str, str]] = None,
                 token: Optional[str] = None) -> None:
        self.token = token
        self.env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "PYTHONUNBUFFERED": "1",
                    "PYTHONFAULTHANDLER": "1",  # a service that hangs prints every thread's stack on SIGABRT
                    **(env or {})}
        self.cmd = [sys.executable, "-m", "omniact_sdk.cli", "serve", "--config", str(config), "--port", "0",
                    "--runs-dir", str(runs), *args]
        self.proc: Optional[subprocess.Popen[str]] = None
        self.url = ""
        self.stdout: list[str] = []
        self.stderr_path = runs.parent / "serve.stderr"

    def start(self, timeout: float = 180.0) -> "Served":
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=open(self.stderr_path, "w"),
                                     text=True, env=self.env, cwd=ROOT)
        found = threading.Event()

        def read() -> None:
            assert self.proc is not None and self.proc.stdout is not None
            for line in self.proc.stdout:
                self.stdout.append(line)
                m = re.search(r"console (http://\S+/)", line)
                if m:
                    self.url = m.group(1).rstrip("/")
                    found.set()
            found.set()

        threading.Thread(target=read, daemon=True).start()
        found.wait(timeout)
        if not self.url:
            self.stop()
            raise AssertionError(f"omniact serve did not start: {''.join(self.stdout)}\n{self.stderr()[-3000:]}")
        return self

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace") if self.stderr_path.exists() else ""

    def call(self, method: str, path: str, body: Any = None, *, headers: Optional[dict[str, str]] = None,
             timeout: float = 30.0) -> tuple[int, Any]:
        return ServiceClient(self.url, token=self.token, timeout=timeout).call(method, path, body, headers=headers)

    def wait_ended(self, request_id: str, timeout: float = 120.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            status, rec = self.call("GET", f"/v1/requests/{request_id}")
            assert status == 200, rec
            if rec["status"] not in ("queued", "running"):
                return rec
            time.sleep(0.2)
        raise AssertionError(f"request {request_id} did not end within {timeout} s")

    def stop(self, timeout: float = 30.0) -> Optional[int]:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.send_signal(signal.SIGABRT)
                try:
                    self.proc.wait(30)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(10)
                raise AssertionError(f"omniact serve did not exit within {timeout:g} s of SIGTERM; its threads:\n"
                                     f"{self.stderr()[-8000:]}") from None
        return self.proc.returncode


class EventReader:
    """Reads ``GET /v1/events`` in a thread; ``events`` grows as they come."""

    def __init__(self, served: Served) -> None:
        self.events: list[dict[str, Any]] = []
        self._cond = threading.Condition()
        u = urlparse(served.url)
        self._conn = http.client.HTTPConnection(u.hostname, u.port, timeout=300)
        self._conn.request("GET", "/v1/events")
        self._resp = self._conn.getresponse()
        assert self._resp.status == 200 and self._resp.getheader("Content-Type", "").startswith("text/event-stream")
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        data: list[str] = []
        try:
            for raw in self._resp:
                line = raw.decode().rstrip("\n")
                if line.startswith("data: "):
                    data.append(line[6:])
                elif not line and data:
                    with self._cond:
                        self.events.append(json.loads("\n".join(data)))
                        self._cond.notify_all()
                    data = []
        except (OSError, ValueError):
            pass

    def wait_for(self, predicate: Any, timeout: float = 60.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                for e in self.events:
                    if predicate(e):
                        return e
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError(f"no such event within {timeout} s; last: {self.events[-5:]}")
                self._cond.wait(left)

    def close(self) -> None:
        self._conn.close()
