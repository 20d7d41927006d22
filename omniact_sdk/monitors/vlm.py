"""The VLM tier: frames (JPEG, base64 data URLs) to an OpenAI-compatible
vision endpoint with the differencing prompt; the answer is parsed and
validated into a :class:`Verdict`.

The model is never told the command (the paper's empty-context setting). The
binary "expected state achieved" is decided afterwards, outside the model, by
matching the verdict against the call: the object must be reported moved to
the target (or remaining there) and not moved anywhere else.

During a call the VLM is too slow to watch at 10 Hz; its session asks the model
only every ``watch_every_s`` seconds, in a background thread, and raises an
anomaly when a verdict says the object was lost or removed.
"""

from __future__ import annotations

import re
import threading
import time
from typing import TYPE_CHECKING, Any, Optional, Sequence

from .base import Anomaly, FrameSet, Monitor, MonitorError, NullSession, Verification, WatchSession, WatchTask
from .prompt import DIFFERENCING_PROMPT, frame_captions
from .verdict import VERDICT_KEYS, Verdict, VerdictParseError, parse_verdict

if TYPE_CHECKING:
    from ..models.openai_chat import OpenAIChatClient

__all__ = ["VLMMonitor", "achieved_from_verdict"]

_VERDICT_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "observed_changes": {"type": "array", "items": {"type": "string"}},
        "objects_moved_or_removed": {"type": "array", "items": {
            "type": "object",
            "properties": {"object": {"type": "string"}, "from": {"type": "string"}, "to": {"type": "string"},
                           "evidence": {"type": "string"}},
            "required": ["object", "from", "to", "evidence"]}},
        "objects_remaining": {"type": "array", "items": {"type": "string"}},
        "gripper_or_arm_state": {"type": "string"},
        "scene_change_notes": {"type": "array", "items": {"type": "string"}},
        "action_context_used": {"type": "boolean"},
        "contradicts_requested_action": {"type": "boolean"},
        "state_update": {"type": "string"},
        "confidence": {"type": "string", "enum": ["low", "medium", "high"]},
    },
    "required": list(VERDICT_KEYS),
}

_LOST = re.compile(r"\b(dropp|fell|fall|slipp|lost|missing|gone|removed|disappear|empty)", re.I)


def _words(text: str) -> set[str]:
    return {w.rstrip("s") for w in re.findall(r"[a-z]+", text.lower().replace("_", " "))}


def _mentions(text: str, name: str) -> bool:
    want = _words(name)
    return bool(want) and want <= _words(text)


def achieved_from_verdict(verdict: Verdict, task: WatchTask) -> Optional[bool]:
    """Did the verdict show the call's expected end state? None: it cannot tell."""
    item, target = task.item, task.target
    if not item or not target:
        return None
    for m in verdict.objects_moved_or_removed:
        if _mentions(m.object, item) or _mentions(item, m.object):
            return _mentions(m.to, target)
    for r in verdict.objects_remaining:
        if _mentions(r, item):
            return _mentions(r, target) and not _mentions(r, task.source or "\0")
    return False if verdict.observed_changes or verdict.state_update else None


class VLMMonitor(Monitor):
    """``client`` is an :class:`OpenAIChatClient` (or options to build one:
    ``base_url``, ``model``, ``timeout``, ``api_key_env``, ...)."""

    name = "vlm"

    def __init__(self, client: Optional["OpenAIChatClient"] = None, *, cameras: Optional[Sequence[str]] = None,
                 during_frames: int = 1, image_format: str = "jpeg", max_tokens: int = 700,
                 watch_every_s: float = 0.0, **client_options: Any) -> None:
        if client is None:
            from ..models.openai_chat import OpenAIChatClient

            client_options.setdefault("timeout", 20.0)
            client_options.setdefault("max_retries", 0)
            client_options.setdefault("response_format", "json_object")
            client = OpenAIChatClient(**client_options)
        elif client_options:
            raise TypeError(f"pass either client or client options, not both: {sorted(client_options)}")
        self.client = client
        self.cameras = list(cameras) if cameras else None
        self.during_frames = during_frames
        self.image_format = image_format
        self.max_tokens = max_tokens
        self.watch_every_s = watch_every_s

    # -- the request -----------------------------------------------------------
    def _images(self, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> tuple[list[Any], list[tuple[str, str]]]:
        cams = self.cameras or sorted(set(before) & set(after))
        moments: list[tuple[str, FrameSet]] = [("before", before)]
        if during and self.during_frames:
            step = max(1, len(during) // self.during_frames)
            moments += [("during", d) for d in list(during)[::step][: self.during_frames]]
        moments.append(("after", after))
        images, labels = [], []
        for moment, frames in moments:
            for cam in cams:
                if cam in frames:
                    images.append(frames[cam])
                    labels.append((moment, cam))
        return images, labels

    def describe(self, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verdict:
        """Ask the model for the differencing verdict. Raises MonitorError on any failure."""
        from ..models.errors import ModelError
        from ..models.openai_chat import system_message, user_message

        images, labels = self._images(before, during, after)
        if not images:
            raise MonitorError("no frames to send to the VLM (check the monitor's cameras)")
        messages = [system_message(DIFFERENCING_PROMPT),
                    user_message(frame_captions(labels), images, image_format=self.image_format)]
        try:
            answer = self.client.chat(messages, schema=_VERDICT_SCHEMA, schema_name="visual_difference",
                                      max_tokens=self.max_tokens)
        except ModelError as exc:
            raise MonitorError(f"the VLM monitor got no usable answer: {exc}") from exc
        try:
            return parse_verdict(answer.text)
        except VerdictParseError as exc:
            raise MonitorError(f"the VLM's answer is not a valid verdict: {exc}") from exc

    # -- Monitor -----------------------------------------------------------------
    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        verdict = self.describe(before, during, after)
        # The model judged without the command; the comparison with it happens here.
        achieved = achieved_from_verdict(verdict, task)
        if achieved is not None:
            verdict = verdict.model_copy(update={"contradicts_requested_action": not achieved})
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0)

    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        if self.watch_every_s <= 0 or not task.is_manipulation:
            return NullSession()
        return _VLMWatch(self, task, before)


class _VLMWatch(WatchSession):
    """Asks the model in the background; ``check`` never blocks on it."""

    def __init__(self, mon: VLMMonitor, task: WatchTask, before: FrameSet) -> None:
        self.mon, self.task, self.before = mon, task, dict(before)
        self.next_at = time.monotonic() + mon.watch_every_s
        self.pending: Optional[threading.Thread] = None
        self.result: Optional[Verdict] = None
        self.error: Optional[BaseException] = None
        self._lock = threading.Lock()

    def _ask(self, frames: FrameSet) -> None:
        try:
            v = self.mon.describe(self.before, [], frames)
            with self._lock:
                self.result = v
        except BaseException as exc:  # handed to check(), which raises it in the watcher
            with self._lock:
                self.error = exc

    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        with self._lock:
            err, verdict, self.error, self.result = self.error, self.result, None, None
        if err is not None:
            raise err
        if verdict is not None:
            for m in verdict.objects_moved_or_removed:
                if _mentions(m.object, self.task.item) and (_LOST.search(m.to) or _LOST.search(m.evidence)):
                    return Anomaly("object_lost", f"the VLM reports the {self.task.item} {m.to}: {m.evidence}",
                                   evidence={"verdict": verdict.as_dict()})
        if (self.pending is None or not self.pending.is_alive()) and time.monotonic() >= self.next_at:
            self.next_at = time.monotonic() + self.mon.watch_every_s
            self.pending = threading.Thread(target=self._ask, args=(dict(frames),), daemon=True, name="omniact-vlm-watch")
            self.pending.start()
        return None
