"""Live progress of agent runs in the terminal."""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from .agent import AgentEvent

_COLOURS = {"OK": "32", "PREEMPTED": "33", "CANCELLED": "33"}


class LivePrinter:
    """Prints one line per event: the request, each call, each result code (in
    colour on a terminal), questions and the end."""

    def __init__(self, stream: TextIO = sys.stdout, *, colour: bool | None = None) -> None:
        self.stream = stream
        self.colour = stream.isatty() if colour is None else colour
        self.t0 = time.monotonic()

    def _paint(self, text: str, code: str) -> str:
        return f"\033[{code}m{text}\033[0m" if self.colour else text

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
        print(line, file=self.stream, flush=True)
