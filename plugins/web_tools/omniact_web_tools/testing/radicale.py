"""A real Radicale (CalDAV server, from PyPI) on loopback for tests and benchmarks,
plus a bearer-token gateway in front of it, the way a token proxy
(oauth2-proxy with ``--pass-basic-auth``, a reverse proxy) maps a token to a
user: Radicale itself knows only Basic auth."""

from __future__ import annotations

import base64
import http.client
import os
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Iterator, Optional

USER, PASSWORD, TOKEN = "alice", "wonderland", "tok-7c1e52d9"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for(port: int, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RuntimeError(f"radicale exited with {proc.returncode}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.05)
    raise RuntimeError(f"radicale did not listen on {port} within {timeout:.0f}s")


@dataclass
class Radicale:
    url: str  # http://127.0.0.1:PORT
    proc: subprocess.Popen
    gateway_url: Optional[str] = None

    def calendar_url(self, name: str, via_gateway: bool = False) -> str:
        return f"{self.gateway_url if via_gateway else self.url}/{USER}/{name}/"

    def version(self) -> str:
        from importlib.metadata import version

        return version("radicale")


def start(folder: Path) -> Radicale:
    port = _free_port()
    (folder / "users").write_text(f"{USER}:{PASSWORD}\n", encoding="utf-8")
    config = folder / "config"
    config.write_text("\n".join([
        "[server]", f"hosts = 127.0.0.1:{port}",
        "[auth]", "type = htpasswd", f"htpasswd_filename = {folder / 'users'}", "htpasswd_encryption = plain",
        "[storage]", f"filesystem_folder = {folder / 'collections'}",
        "[rights]", "type = owner_only",
        "[logging]", "level = warning",
    ]) + "\n", encoding="utf-8")
    log = open(folder / "radicale.log", "wb")
    proc = subprocess.Popen([sys.executable, "-m", "radicale", "--config", str(config)], stdout=log,
                            stderr=subprocess.STDOUT, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        _wait_for(port, proc)
    except Exception:
        proc.kill()
        raise
    return Radicale(f"http://127.0.0.1:{port}", proc)


def stop(server: Radicale) -> None:
    server.proc.terminate()
    try:
        server.proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        server.proc.kill()


def bearer_gateway(upstream: str) -> tuple[ThreadingHTTPServer, str]:
    """Forward requests carrying ``Bearer TOKEN`` to Radicale as alice; 401 otherwise."""
    target = upstream.removeprefix("http://")
    basic = "Basic " + base64.b64encode(f"{USER}:{PASSWORD}".encode()).decode()

    class Handler(BaseHTTPRequestHandler):
        def _forward(self) -> None:
            if self.headers.get("Authorization") != f"Bearer {TOKEN}":
                self.send_response(401)
                self.send_header("WWW-Authenticate", 'Bearer realm="calendar"')
                self.send_header("Content-Length", "0")
                self.end_headers()
                return
            body = self.rfile.read(int(self.headers.get("Content-Length") or 0))
            headers = {k: v for k, v in self.headers.items() if k.lower() not in ("authorization", "host")}
            conn = http.client.HTTPConnection(target, timeout=10)
            conn.request(self.command, self.path, body=body, headers={**headers, "Authorization": basic})
            resp = conn.getresponse()
            data = resp.read()
            self.send_response(resp.status)
            for k, v in resp.getheaders():
                if k.lower() not in ("transfer-encoding", "connection", "content-length"):
                    self.send_header(k, v)
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)
            conn.close()

        do_GET = do_REPORT = do_PROPFIND = do_PUT = do_OPTIONS = _forward

        def log_message(self, *_args: object) -> None:
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}"


def upload(server: Radicale, name: str, ics: bytes) -> str:
    """Create calendar ``name`` and store ``ics`` in it, one object per UID (as
    clients do), with the real caldav client. Returns the calendar URL."""
    import caldav
    import icalendar

    client = caldav.DAVClient(url=server.url + "/", username=USER, password=PASSWORD)
    calendar = client.principal().make_calendar(name=name, cal_id=name)
    source = icalendar.Calendar.from_ical(ics)
    zones = list(source.walk("VTIMEZONE"))
    by_uid: dict[str, list] = {}
    for event in source.walk("VEVENT"):
        by_uid.setdefault(str(event["UID"]), []).append(event)
    for events in by_uid.values():
        one = icalendar.Calendar()
        one.add("prodid", "-//omniact tests//EN")
        one.add("version", "2.0")
        for part in [*zones, *events]:
            one.add_component(part)
        calendar.save_event(one.to_ical().decode("utf-8"))
    return server.calendar_url(name)


def running(folder: Path) -> Iterator[Radicale]:
    server = start(folder)
    gateway, gateway_url = bearer_gateway(server.url)
    server.gateway_url = gateway_url
    try:
        yield server
    finally:
        gateway.shutdown()
        stop(server)
