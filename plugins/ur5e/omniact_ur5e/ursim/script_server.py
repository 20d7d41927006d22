"""Script ports (30001 primary, 30002 secondary, 30003 realtime): URScript
text in, run as a program. ur_rtde's ScriptClient keeps the socket open after
sending, so a program is taken as complete at its top-level ``end`` line (or
after a short pause in the stream, for one-line commands)."""

from __future__ import annotations

import re
import socket

from .controller import Controller
from .listener import ThreadedListener

_END = re.compile(r"^end\s*$", re.M)
_IDLE = 0.05  # s without data: what arrived so far is one program


class ScriptServer(ThreadedListener):
    def __init__(self, host: str, port: int, ctrl: Controller) -> None:
        self.ctrl = ctrl
        super().__init__(host, port, f"script-{port}")


    def _serve(self, sock: socket.socket) -> None:
        buf = ""
        with sock:
            sock.settimeout(_IDLE)
            while True:
                try:
                    data = sock.recv(65536)
                    if not data:
                        break
                    buf += data.decode("utf-8", "replace")
                    buf = self._take(buf)
                except socket.timeout:
                    if buf.strip():
                        self.ctrl.run_program(buf)
                        buf = ""
                except OSError:
                    return
        if buf.strip():
            self.ctrl.run_program(buf)

    def _take(self, buf: str) -> str:
        stripped = buf.lstrip()
        if not stripped.startswith(("def ", "sec ")):
            return buf
        m = _END.search(buf)
        if m is None:
            return buf
        self.ctrl.run_program(buf[:m.end()])
        return buf[m.end():]

