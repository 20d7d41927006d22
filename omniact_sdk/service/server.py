"""Running the service: bind (loopback unless a token is set), start the
deployment, serve with uvicorn, and end cleanly on SIGTERM / SIGINT.

The first signal cancels the running request at once (devices halted, the
call reported CANCELLED, memory records it) and asks uvicorn to stop; open
event streams get ``graceful_s`` to close; then the deployment is closed
(devices shut down, memory closed) and the process exits 0. A second signal
of the same kind ends the process the default way. Under systemd
(``Type=notify``) ``READY=1`` is sent once the deployment is up and the port
is bound, ``STOPPING=1`` when the signal comes.
"""

from __future__ import annotations

import faulthandler
import json
import logging
import os
import signal
import socket
import sys
import threading
import time
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Optional, TextIO

from ..errors import require

__all__ = ["JsonFormatter", "bind_socket", "sd_notify", "serve"]

log = logging.getLogger("omniact.service")


class JsonFormatter(logging.Formatter):
    """One JSON object per log line (for journald, Loki, docker logs)."""

    def format(self, record: logging.LogRecord) -> str:
        out: dict[str, Any] = {"t": round(record.created, 3), "level": record.levelname.lower(),
                               "logger": record.name}
        message = record.getMessage()
        try:  # the access log already writes JSON: nest it
            parsed = json.loads(message) if message.startswith("{") else None
        except ValueError:
            parsed = None
        if isinstance(parsed, dict):
            out.update(parsed)
        else:
            out["msg"] = message
        if record.exc_info:
            out["exc"] = self.formatException(record.exc_info)
        return json.dumps(out, default=str)


def sd_notify(state: str) -> bool:
    """systemd's readiness protocol: a datagram to ``$NOTIFY_SOCKET`` (no-op outside systemd)."""
    address = os.environ.get("NOTIFY_SOCKET")
    if not address:
        return False
    if address.startswith("@"):  # an abstract socket
        address = "\0" + address[1:]
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as s:
            s.connect(address)
            s.sendall(state.encode())
        return True
    except OSError as exc:
        log.warning("sd_notify(%s) failed: %s", state, exc)
        return False


def bind_socket(host: str, port: int) -> socket.socket:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host.strip("[]"), port))
    except OSError as exc:
        sock.close()
        from ..errors import ConfigError

        raise ConfigError(f"serve: cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


@contextmanager
def _signals(on_first: Callable[[int], None]) -> Iterator[None]:
    seen: list[int] = []

    def handle(signum: int, frame: Any) -> None:
        if signum in seen:  # the second one of a kind: the default behaviour
            signal.signal(signum, signal.SIG_DFL)
            signal.raise_signal(signum)
            return
        seen.append(signum)
        on_first(signum)

    previous = {s: signal.signal(s, handle) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


#: Seconds from SIGTERM/SIGINT to a forced exit when the orderly stop hangs.
STOP_DEADLINE_S = 20.0


def serve(service: Any, *, host: str, port: int, graceful_s: float = 2.0,
          announce: Optional[TextIO] = None) -> int:
    """Start ``service`` (a :class:`~.core.Service`), serve until a signal, close it. Returns the exit code."""
    uvicorn = require("uvicorn", distribution="omniact-sdk", extra="serve")
    from .app import create_app

    service.settings.check_bind()
    sock = bind_socket(host, port)  # before the deployment starts: a taken port fails fast
    bound = sock.getsockname()[1]
    try:
        service.start()
    except BaseException:
        sock.close()
        raise
    app = create_app(service)
    config = uvicorn.Config(app, log_config=None, access_log=False, lifespan="off",
                            timeout_graceful_shutdown=graceful_s, ws="none")
    server = uvicorn.Server(config)

    @contextmanager
    def no_capture() -> Iterator[None]:  # our handlers, not uvicorn's (it would re-raise the signal at exit)
        yield

    server.capture_signals = no_capture  # type: ignore[method-assign]
    stopped_by: list[int] = []

    def first_signal(signum: int) -> None:
        stopped_by.append(signum)
        name = signal.Signals(signum).name
        log.warning("%s received: cancelling the running request, halting the devices, stopping", name)
        sd_notify("STOPPING=1")
        server.should_exit = True
        # A bounded stop even if something hangs: past the deadline every thread's stack goes to
        # stderr (so the hang can be found) and the process exits 1; the devices were halted first.
        faulthandler.dump_traceback_later(STOP_DEADLINE_S, exit=True)
        # Not in the handler itself: it may interrupt a thread that holds the executor's lock.
        threading.Thread(target=service.halt_now, args=(f"{name} received",), name="omniact-signal-stop",
                         daemon=True).start()

    display = "localhost" if host in ("127.0.0.1", "::1", "localhost") else host
    url = f"http://{'[' + display + ']' if ':' in display else display}:{bound}/"
    out = announce or sys.stdout
    t_stop = None
    with _signals(first_signal):  # before READY: a stop right after it must find our handlers
        print(f"omniact serve: deployment {service.deployment.name!r} up; console {url} "
              f"(API {url}docs, events {url}v1/events)", file=out, flush=True)
        sd_notify(f"READY=1\nSTATUS=serving on {host}:{bound}")
        try:
            server.run(sockets=[sock])
        finally:
            t_stop = time.monotonic()
            summary = service.close()
            sock.close()
    log.info(json.dumps({"event": "stopped", "signal": stopped_by[0] if stopped_by else None,
                         "close_s": round(time.monotonic() - t_stop, 3), **summary}))
    print(f"omniact serve: stopped; devices {summary.get('devices')}", file=out, flush=True)
    return 0
