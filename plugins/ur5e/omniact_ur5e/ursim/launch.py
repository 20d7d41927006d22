"""Start the emulator in a child process and talk to its test control channel."""

from __future__ import annotations

import json
import random
import socket
import subprocess
import sys
import time
from typing import Any, Optional, Sequence


def free_loopback_host() -> str:
    """A 127.x.y.z address whose RTDE, dashboard and script ports are free
    (ur_rtde cannot be pointed at other port numbers)."""
    for _ in range(50):
        host = f"127.{random.randint(1, 254)}.{random.randint(1, 254)}.{random.randint(2, 254)}"
        try:
            for port in (30004, 29999, 30003):
                with socket.socket() as s:
                    s.bind((host, port))
        except OSError:
            continue
        return host
    raise RuntimeError("no free 127.x.y.z address for the emulator")


class URSim:
    """A running emulator process."""

    def __init__(self, proc: subprocess.Popen, info: dict[str, Any]) -> None:
        self.proc = proc
        self.host: str = info["host"]
        self.ports: dict[str, int] = {k: v for k, v in info.items() if k != "host"}
        self._sock: Optional[socket.socket] = None
        self._file: Any = None

    def control(self, op: str, **args: Any) -> dict[str, Any]:
        if self._sock is None:
            self._sock = socket.create_connection((self.host, self.ports["control"]), timeout=5)
            self._file = self._sock.makefile("rb")
        self._sock.sendall(json.dumps({"op": op, **args}).encode() + b"\n")
        reply = json.loads(self._file.readline())
        if "error" in reply:
            raise RuntimeError(f"ursim: {reply['error']}")
        return reply

    def state(self) -> dict[str, Any]:
        return self.control("state")

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        for stream in (self.proc.stdin, self.proc.stdout):
            if stream is not None:
                stream.close()

    def __enter__(self) -> "URSim":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def start_ursim(host: Optional[str] = None, args: Sequence[str] = (), timeout: float = 20.0) -> URSim:
    """Run ``omniact-ursim`` on ``host`` (a free 127.x.y.z when None) and wait until it listens."""
    host = host or free_loopback_host()
    proc = subprocess.Popen([sys.executable, "-m", "omniact_ur5e.ursim", "--host", host, *args],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    end = time.monotonic() + timeout
    assert proc.stdout is not None
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if line.startswith("URSIM READY "):
            return URSim(proc, json.loads(line[len("URSIM READY "):]))
        if not line and proc.poll() is not None:
            break
    proc.kill()
    proc.wait()
    raise RuntimeError(f"omniact-ursim did not start on {host} (exit code {proc.returncode})")
