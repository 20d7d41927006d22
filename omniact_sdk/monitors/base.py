"""The monitor contract: every tier (fast pixels, VLM, cascade) implements it.

A monitor works per physical call. :meth:`Monitor.begin` learns what it needs
from the *before* frames and returns a :class:`WatchSession`; the executor
calls :meth:`WatchSession.check` with the newest frames at the monitor rate
and halts the devices when it returns an :class:`Anomaly`. After the call,
:meth:`Monitor.verify` compares before / during / after frames and returns a
:class:`Verification` holding the paper's :class:`Verdict`.

Monitors see pixels (``Frame`` objects keyed by camera name) and what the call
names (object, source, target); never simulator state.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, Mapping, Optional, Sequence

from ..errors import OmniActError
from .verdict import Verdict

if TYPE_CHECKING:
    from ..hal.camera import Frame
    from ..validation import BoundCall

__all__ = ["Anomaly", "AnomalyKind", "FrameSet", "colour_frames", "Monitor", "MonitorError", "Verification", "WatchSession",
           "WatchTask"]

#: Frames taken at (about) one moment, by camera name (colour, and depth from depth cameras).
FrameSet = Mapping[str, "Frame"]


def colour_frames(frames: FrameSet) -> dict[str, "Frame"]:
    """The colour frames of a set (depth frames, ``32FC1``/``16UC1``, left out)."""
    return {c: f for c, f in frames.items() if getattr(f, "encoding", "rgb8") not in DEPTH_ENCODINGS}


DEPTH_ENCODINGS = ("32FC1", "16UC1")

AnomalyKind = Literal[
    "object_lost",  # the object is no longer in the gripper and not at the target
    "object_missing",  # the object is not where it should be (gone from the source)
    "object_displaced",  # the object moved before the gripper reached it
    "no_progress",  # nothing in view changed for too long
    "path_blocked",  # the way ahead is obstructed
]


class MonitorError(OmniActError, RuntimeError):
    """A monitor could not judge (bad configuration, endpoint failure, bad answer)."""


@dataclass(frozen=True)
class WatchTask:
    """What a monitor may know about a call: the skill and the names it was
    given (the object, where it is, where it goes), not the simulator's state."""

    skill: str
    parameters: dict[str, Any] = field(default_factory=dict)

    @property
    def item(self) -> str:
        return str(self.parameters.get("item_name") or self.parameters.get("target") or "")

    @property
    def source(self) -> str:
        return str(self.parameters.get("source") or "")

    @property
    def target(self) -> str:
        return str(self.parameters.get("target_location") or self.parameters.get("target") or "")

    @property
    def is_manipulation(self) -> bool:
        return "item_name" in self.parameters and "target" in self.parameters

    @classmethod
    def from_call(cls, bound: "BoundCall") -> "WatchTask":
        return cls(skill=bound.skill.name, parameters=bound.params.model_dump())


@dataclass(frozen=True)
class Anomaly:
    """A reason to halt now."""

    kind: AnomalyKind
    message: str
    camera: str = ""
    sim_time: Optional[float] = None  # of the frame that showed it
    timestamp: Optional[float] = None  # time.monotonic() of that frame
    evidence: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "message": self.message, "camera": self.camera, "sim_time": self.sim_time,
                "evidence": dict(self.evidence)}


@dataclass
class Verification:
    """A post-action check. ``achieved`` is the binary answer the benchmark
    scores (None: the monitor cannot tell); ``verdict`` is what the planner gets."""

    monitor: str
    verdict: Verdict
    achieved: Optional[bool]
    latency_s: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)


class WatchSession(ABC):
    """The per-call state of a monitor while one physical call runs. ``check``
    is called from one thread at a time; it must be quick and must not block."""

    @abstractmethod
    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        """Judge the newest frames; an :class:`Anomaly` means halt now."""

    def close(self) -> None:
        """Release anything the session holds."""


class Monitor(ABC):
    """One monitor tier. Implementations are registered through the
    ``omniact_register_monitors`` hook and must be safe to use from several
    threads (keep per-call state in the session)."""

    name: str = "monitor"

    @abstractmethod
    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        """Start watching one call, given the frames taken just before it."""

    @abstractmethod
    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        """Compare before / during / after frames after the call ended."""

    def close(self) -> None:
        """Release clients or threads."""


class NullSession(WatchSession):
    """Watches nothing (a monitor that only verifies, or a skill it cannot watch)."""

    def check(self, frames: FrameSet) -> Optional[Anomaly]:
        return None
