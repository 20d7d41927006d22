"""The cascade: the fast tier always runs (it alone watches at the monitor
rate, so preemption never waits for a model); the VLM tier confirms the
post-action check when configured.

``confirm``:
``always``     ask the VLM after every physical call; achieved only if both say so
``uncertain``  ask it only when the fast verdict's confidence is not high
``never``      the fast tier alone (same as ``fast``)

If the VLM fails (timeout, bad JSON, endpoint down) the fast verdict stands and
the failure is written into ``scene_change_notes`` and ``details``.
"""

from __future__ import annotations

import time
from typing import Any, Literal, Optional, Sequence

from .base import FrameSet, Monitor, MonitorError, Verification, WatchSession, WatchTask

__all__ = ["CascadeMonitor"]

Confirm = Literal["always", "uncertain", "never"]


class CascadeMonitor(Monitor):
    name = "cascade"

    def __init__(self, fast: Monitor, vlm: Optional[Monitor] = None, *, confirm: Confirm = "always") -> None:
        if confirm not in ("always", "uncertain", "never"):
            raise ValueError(f"confirm must be always, uncertain or never, not {confirm!r}")
        self.fast = fast
        self.vlm = vlm
        self.confirm = confirm

    @classmethod
    def from_options(cls, *, fast: Optional[dict[str, Any]] = None, vlm: Optional[dict[str, Any]] = None,
                     confirm: Confirm = "always") -> "CascadeMonitor":
        from .fast import FastMonitor
        from .vlm import VLMMonitor

        if not fast:
            raise MonitorError("the cascade needs fast = {calibration = ...} options for its pixel tier")
        return cls(FastMonitor(**fast), VLMMonitor(**vlm) if vlm else None, confirm=confirm)

    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        return self.fast.begin(task, before)

    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        first = self.fast.verify(task, before, during, after)
        ask = self.vlm is not None and (self.confirm == "always" or
                                        (self.confirm == "uncertain" and first.verdict.confidence != "high"))
        if not ask:
            return Verification(self.name, first.verdict, first.achieved, time.perf_counter() - t0,
                                {"fast": first.details, "vlm": "not asked"})
        try:
            second = self.vlm.verify(task, before, during, after)  # type: ignore[union-attr]
        except MonitorError as exc:
            notes = list(first.verdict.scene_change_notes) + [f"VLM confirmation failed: {exc}"]
            verdict = first.verdict.model_copy(update={"scene_change_notes": notes})
            return Verification(self.name, verdict, first.achieved, time.perf_counter() - t0,
                                {"fast": first.details, "vlm_error": str(exc)})
        if second.achieved is None:
            achieved = first.achieved
        elif first.achieved is None:
            achieved = second.achieved
        else:
            achieved = first.achieved and second.achieved  # a success must be seen by both
        notes = list(second.verdict.scene_change_notes)
        if first.achieved != second.achieved:
            notes.append(f"the pixel tier and the VLM disagree (pixels: {first.achieved}, VLM: {second.achieved})")
        verdict = second.verdict.model_copy(update={"scene_change_notes": notes,
                                                    "contradicts_requested_action": achieved is False})
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0,
                            {"fast": first.details, "fast_achieved": first.achieved, "vlm_achieved": second.achieved})

    def close(self) -> None:
        self.fast.close()
        if self.vlm is not None:
            self.vlm.close()
