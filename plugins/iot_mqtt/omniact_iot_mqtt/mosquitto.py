"""Run a real Mosquitto broker on a loopback port (tests, benchmarks, CI).

Mosquitto drops to the ``mosquitto`` user when started as root, so its
working folder must be readable by that user; no pid file is used, the
process is kept as a child instead.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Optional


def mosquitto_binary() -> Optional[str]:
    found = shutil.which("mosquitto")
    if found:
        return found
    return "/usr/sbin/mosquitto" if os.access("/usr/sbin/mosquitto", os.X_OK) else None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def port_in_use(port: int) -> bool:
    """Whether something listens on 127.0.0.1:port. SO_REUSEADDR, as Mosquitto
    sets it: a port left in TIME_WAIT by a killed broker (a restart) is free."""
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False


def _accepts(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def listener_owned_by(pid: int, port: int) -> Optional[bool]:
    """Whether process ``pid`` holds the listening socket on ``port`` (Linux:
    /proc/net/tcp and the process's fds); None where /proc cannot tell."""
    try:
        lines = Path("/proc/net/tcp").read_text().splitlines()[1:]
        fds = list(Path(f"/proc/{pid}/fd").iterdir())
    except OSError:
        return None
    inodes = set()
    for line in lines:
        cols = line.split()
        if len(cols) > 9 and cols[3] == "0A" and int(cols[1].rsplit(":", 1)[1], 16) == port:  # 0A: LISTEN
            inodes.add(cols[9])
    if not inodes:
        return False
    for fd in fds:
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:[") and target[8:-1] in inodes:
            return True
    return False


class MosquittoBroker:
    """``with MosquittoBroker() as broker: broker.url``; ``kill()`` and
    ``start()`` again reuse the same port (a broker restart)."""

    def __init__(self, port: Optional[int] = None, *, extra_config: str = "",
                 binary: Optional[str] = None) -> None:
        self.binary = binary or mosquitto_binary()
        if self.binary is None:
            raise FileNotFoundError("mosquitto is not installed (Debian: apt-get install mosquitto)")
        self.port = port or free_port()
        self.extra_config = extra_config
        self._dir = Path(tempfile.mkdtemp(prefix="omniact-mosquitto-"))
        self._dir.chmod(0o755)
        self.proc: Optional[subprocess.Popen[bytes]] = None

    @property
    def url(self) -> str:
        return f"mqtt://127.0.0.1:{self.port}"

    @property
    def folder(self) -> Path:
        return self._dir

    def start(self, timeout: float = 5.0) -> "MosquittoBroker":
        """Start and wait until *this* process listens. A port another process
        already listens on is an error: connecting to it would reach the other
        broker and look like success."""
        if port_in_use(self.port):
            raise RuntimeError(f"port 127.0.0.1:{self.port} is already in use by another process; "
                               "not starting a second broker there")
        conf = self._dir / "mosquitto.conf"
        extra = self.extra_config
        if "allow_anonymous" not in extra:
            extra += "\nallow_anonymous true"
        conf.write_text(f"listener {self.port} 127.0.0.1\npersistence false\n"
                        f"log_dest stderr\nlog_type error\n{extra}\n")
        conf.chmod(0o644)
        log = open(self._dir / "mosquitto.log", "ab")
        self.proc = subprocess.Popen([self.binary, "-c", str(conf)], stdout=log, stderr=log)
        log.close()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"mosquitto exited with {self.proc.returncode}: {self.log()[-500:]}")
            owner = listener_owned_by(self.proc.pid, self.port)
            if owner is True or (owner is None and _accepts(self.port)):
                return self
            time.sleep(0.02)
        self.stop()
        raise TimeoutError(f"mosquitto did not listen on 127.0.0.1:{self.port} within {timeout:g} s")

    def kill(self) -> None:
        """SIGKILL: the broker vanishes without a word (a crash)."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)
        self.proc = None

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.proc = None

    def log(self) -> str:
        path = self._dir / "mosquitto.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def cleanup(self) -> None:
        self.stop()
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> "MosquittoBroker":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.cleanup()
