"""Live progress of agent runs in the terminal."""

from __future__ import annotations

import re
import sys
import time
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from .agent import AgentEvent

_COLOURS = {"OK": "32", "PREEMPTED": "33", "CANCELLED": "33"}
# C0 and C1 control characters (ESC starts every terminal escape sequence), and DEL.
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")


def printable(text: str) -> str:
    """``text`` safe for a terminal: tool results may carry escape sequences (clear
    the screen, set the window title, move the cursor); they are shown, not obeyed."""
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", str(text))


class LivePrinter:
    """Prints one line per event: the request, each call, each result code (in
    colour on a terminal), questions and the end."""

    def __init__(self, stream: TextIO = sys.stdout, *, colour: bool | None = None) -> None:
        self.stream = stream
        self.colour = stream.isatty() if colour is None else colour
        self.t0 = time.monotonic()

    def _paint(self, text: str, code: str) -> str:
        return f"\033[{code}m{printable(text)}\033[0m" if self.colour else text

    def __call__(self, event: "AgentEvent") -> None:
        t = f"{time.monotonic() - self.t0:6.1f}s"
        if event.kind == "request":
            self.t0 = time.monotonic()
            line = f"> {event.text}"
        elif event.kind == "call":
            line = f"{t}  step {event.step_number:>2}  -> {event.text}"
        elif event.kind == "result":
            code = event.data.get("code", "")
            line = f"{t}  step {event.step_number:>2}  <- " + self._paint(event.text, _COLOURS.get(code, "31"))
        elif event.kind == "invalid":
            line = f"{t}  step {event.step_number:>2}  !! invalid step: {event.text.splitlines()[1:2]}"
        elif event.kind == "question":
            line = f"{t}  ?? {event.text}"
        elif event.kind == "done":
            report = event.data.get("final_report")
            line = f"{t}  == {event.text}" + (f": \"{report}\"" if report else "")
            if event.data.get("error"):
                line += f" ({event.data['error']})"
        else:
            line = f"{t}  {event.kind}: {event.text}"
        print(printable(line) if not self.colour else _keep_own_colour(line), file=self.stream, flush=True)


def _keep_own_colour(line: str) -> str:
    """Escape every control character except the colour codes :meth:`LivePrinter._paint` added."""
    own = re.compile(r"\033\[(?:3[1-3]|0)m")
    return "".join(printable(part) + (sep or "") for part, sep in
                   zip(own.split(line), own.findall(line) + [""]))
