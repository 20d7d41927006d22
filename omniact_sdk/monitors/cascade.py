"""The cascade, by cost: the fast tier always watches (it alone runs at the
monitor rate, so preemption never waits for a model); the post-action check
asks the tiers cheapest first and stops at the first confident answer:

1. ``depth``   (optional) new surface inside the target's 3-D volume, from calibrated depth cameras;
2. ``fast``    the pixel tier (colour models; blind to white, grey and black objects);
3. ``learned`` (optional) the CNN over before / after crops, when the cheap tiers are unsure or blind;
4. ``vlm``     (optional) the vision-language model, per ``confirm``.

A cheap tier decides when its verdict is ``high`` confidence (the last
configured cheap tier decides whatever its confidence). ``details["decided_by"]``
names the tier whose answer stands, so a benchmark can report each tier's share.

``confirm`` (the VLM):
``always``     ask the VLM after every physical call; achieved only if both say so
``uncertain``  ask it only when the cheap tiers' answer is not high confidence
``never``      the cheap tiers alone

If the VLM fails (timeout, bad JSON, endpoint down) the cheap verdict stands and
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

    def __init__(self, fast: Monitor, vlm: Optional[Monitor] = None, *, confirm: Confirm = "always",
                 depth: Optional[Monitor] = None, learned: Optional[Monitor] = None) -> None:
        if confirm not in ("always", "uncertain", "never"):
            raise ValueError(f"confirm must be always, uncertain or never, not {confirm!r}")
        self.fast = fast
        self.vlm = vlm
        self.depth = depth
        self.learned = learned
        self.confirm = confirm

    @classmethod
    def from_options(cls, *, fast: Optional[dict[str, Any]] = None, vlm: Optional[dict[str, Any]] = None,
                     confirm: Confirm = "always", depth: Optional[dict[str, Any]] = None,
                     learned: Optional[dict[str, Any]] = None) -> "CascadeMonitor":
        from .fast import FastMonitor
        from .vlm import VLMMonitor

        if not fast:
            raise MonitorError("the cascade needs fast = {calibration = ...} options for its pixel tier")
        cal = fast.get("calibration")
        dep = lrn = None
        if depth is not None:
            from .depth import DepthMonitor

            dep = DepthMonitor(**{"calibration": cal, **depth})
        if learned is not None:
            from .learned import LearnedMonitor

            lrn = LearnedMonitor(**{"calibration": cal, **learned})
        return cls(FastMonitor(**fast), VLMMonitor(**vlm) if vlm else None, confirm=confirm, depth=dep, learned=lrn)

    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        return self.fast.begin(task, before)

    def _cheap(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet
               ) -> tuple[str, Verification, dict[str, Any]]:
        """The first confident answer of the cheap tiers, cheapest first: (tier, verification, per-tier details)."""
        tiers = [(n, m) for n, m in (("depth", self.depth), ("fast", self.fast), ("learned", self.learned))
                 if m is not None]
        seen: dict[str, Any] = {}
        answers: list[tuple[str, Verification]] = []
        for i, (name, mon) in enumerate(tiers):
            try:
                ver = mon.verify(task, before, during, after)
            except MonitorError as exc:  # a tier that cannot judge passes the question on
                seen[name] = {"error": str(exc)}
                continue
            seen[name] = {"achieved": ver.achieved, "confidence": ver.verdict.confidence,
                          "ms": round(ver.latency_s * 1000, 3), **({"details": ver.details} if ver.details else {})}
            if ver.achieved is None:
                continue
            answers.append((name, ver))
            if ver.verdict.confidence == "high" or i == len(tiers) - 1:
                return name, ver, seen
        if answers:  # nobody was sure: the most expensive tier that answered
            return answers[-1][0], answers[-1][1], seen
        fast = self.fast.verify(task, before, during, after)
        return "fast", fast, seen

    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        tier, first, tiers = self._cheap(task, before, during, after)
        base = {"decided_by": tier, "tiers": tiers, "fast": tiers.get("fast", {}).get("details", first.details)}
        ask = self.vlm is not None and (self.confirm == "always" or
                                        (self.confirm == "uncertain" and first.verdict.confidence != "high"))
        if not ask:
            return Verification(self.name, first.verdict, first.achieved, time.perf_counter() - t0,
                                {**base, "vlm": "not asked"})
        try:
            second = self.vlm.verify(task, before, during, after)  # type: ignore[union-attr]
        except MonitorError as exc:
            notes = list(first.verdict.scene_change_notes) + [f"VLM confirmation failed: {exc}"]
            verdict = first.verdict.model_copy(update={"scene_change_notes": notes})
            return Verification(self.name, verdict, first.achieved, time.perf_counter() - t0,
                                {**base, "vlm_error": str(exc)})
        if second.achieved is None:
            achieved = first.achieved
        elif first.achieved is None:
            achieved = second.achieved
            base["decided_by"] = "vlm"
        else:
            achieved = first.achieved and second.achieved  # a success must be seen by both
            if achieved != first.achieved:
                base["decided_by"] = "vlm"
        notes = list(second.verdict.scene_change_notes)
        if first.achieved != second.achieved:
            notes.append(f"the {tier} tier and the VLM disagree ({tier}: {first.achieved}, VLM: {second.achieved})")
        verdict = second.verdict.model_copy(update={"scene_change_notes": notes,
                                                    "contradicts_requested_action": achieved is False})
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0,
                            {**base, "fast_achieved": first.achieved, "vlm_achieved": second.achieved})

    def close(self) -> None:
        for m in (self.fast, self.vlm, self.depth, self.learned):
            if m is not None:
                m.close()
