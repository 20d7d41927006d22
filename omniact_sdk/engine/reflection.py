"""Failure reflections: every preemption and every failed call becomes a
record of what happened, its probable cause and a corrective strategy, for
reflective memory (paper §3.3-3.4). Model-free: the cause is read from the
result code, the monitor's anomaly and verdict."""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Optional, Union

from ..actions import Domain, ResultCode

if TYPE_CHECKING:
    from ..actions import CallOutcome

__all__ = ["FailureReflection", "ReflectionSink", "deliver", "reflect"]

log = logging.getLogger("omniact.engine.reflection")

_CAUSES: dict[str, tuple[str, str]] = {
    # anomaly kind -> (probable cause, corrective strategy)
    "object_lost": ("the grasp did not hold or the object was taken from the gripper during the motion",
                    "observe the scene, locate the object again and retry with a firmer or re-centred grasp"),
    "object_missing": ("the object was not where the call said it is",
                       "call get_observation to find where the object is before picking it"),
    "object_displaced": ("the object moved before the gripper reached it",
                         "re-observe the source and plan the grasp from the object's new position"),
    "no_progress": ("the motion stalled: nothing in view changed",
                    "check for an obstruction or a stuck device, then retry or ask for help"),
    "path_blocked": ("the way ahead is obstructed", "choose another route or ask a person to clear the way"),
    "monitor_error": ("the visual monitor failed, so the motion could not be supervised",
                      "check the monitor (camera frames, model endpoint) before resuming physical actions"),
    "emergency_stop": ("an emergency stop was triggered", "wait until the stop is cleared by a person"),
}

_CODE_CAUSES: dict[ResultCode, tuple[str, str]] = {
    ResultCode.TIMEOUT: ("the device or service did not confirm in time",
                         "retry once; if it times out again, report that the device is not responding"),
    ResultCode.MISMATCH: ("the device reported a different state than requested",
                          "read back the device state and retry with a supported value"),
    ResultCode.REJECTED: ("the request was refused (invalid value, safety limit or e-stop)",
                          "change the parameters to allowed values instead of repeating the call"),
    ResultCode.UNAVAILABLE: ("the device or service is unreachable", "try an alternative or tell the user it is offline"),
    ResultCode.NOT_FOUND: ("the named device, place or object does not exist or is not there",
                           "use a name from the known list or observe first"),
    ResultCode.INVALID: ("the call did not validate", "fix the parameters to match the skill's schema"),
    ResultCode.CANCELLED: ("the call was cancelled", "re-plan from the current state"),
    ResultCode.FAILED: ("the action ran but did not achieve its goal", "observe the result and re-plan the step"),
    ResultCode.ERROR: ("the skill raised an unexpected error", "report the error; do not repeat the same call blindly"),
}


@dataclass
class FailureReflection:
    """One failure, ready for reflective memory."""

    what: str
    root_cause: str
    corrective_strategy: str
    skill: str
    parameters: dict[str, Any] = field(default_factory=dict)
    preempted: bool = False
    code: str = ""
    domain: str = ""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: Where reflections go: a HierarchicalMemory (anything with ``record``) or a callable.
ReflectionSink = Union[Callable[[FailureReflection], Any], Any]


def reflect(outcome: "CallOutcome", domain: Domain) -> Optional[FailureReflection]:
    """The reflection for a failed outcome; None when the call succeeded."""
    res = outcome.result
    if res.ok:
        return None
    data = res.data or {}
    anomaly = (data.get("preemption") or {}).get("anomaly") or {}
    kind = anomaly.get("kind") or ("monitor_error" if data.get("monitor_error") else None)
    if res.code is ResultCode.REJECTED and data.get("emergency_stop"):
        kind = "emergency_stop"
    cause, fix = _CAUSES.get(kind or "", _CODE_CAUSES.get(res.code, ("unknown", "re-plan from the current state")))
    if outcome.state_update and res.code is not ResultCode.PREEMPTED:
        cause = f"{cause} (monitor: {outcome.state_update})"
    call = outcome.call
    what = f"{call.action}({', '.join(f'{k}={v!r}' for k, v in call.parameters.items())}) -> {res.code.value}"
    if res.message:
        what += f": {res.message}"
    return FailureReflection(what=what[:600], root_cause=cause, corrective_strategy=fix, skill=call.action,
                             parameters=dict(call.parameters), preempted=res.code is ResultCode.PREEMPTED,
                             code=res.code.value, domain=domain.value)


def deliver(sink: ReflectionSink, reflection: FailureReflection) -> Optional[str]:
    """Hand a reflection to its sink; returns an error text instead of raising."""
    try:
        if hasattr(sink, "record"):
            from ..memory.events import Failure

            sink.record(Failure(what=reflection.what, skill=reflection.skill, parameters=reflection.parameters,
                                root_cause=reflection.root_cause, corrective_strategy=reflection.corrective_strategy,
                                preempted=reflection.preempted))
        else:
            sink(reflection)
    except Exception as exc:  # memory failing must not turn into an execution failure
        log.warning("reflection sink failed: %s", exc)
        return f"{type(exc).__name__}: {exc}"
    return None
