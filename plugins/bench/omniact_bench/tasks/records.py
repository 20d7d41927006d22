"""Recorded data the evaluator reads, normalised from a run folder's records:
the calls the executor answered, what was said, the oracle's state."""

from __future__ import annotations

import functools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

from omniact_sdk.trace import read_steps

__all__ = ["CallRecord", "calls_from_steps", "load_run", "norm", "read_steps", "spoken_from_calls", "to_plain"]

@functools.lru_cache(maxsize=1)
def skill_aliases() -> dict[str, str]:
    """{alias: canonical name} (lower case) of every installed skill: a trace may
    carry an alias (``control_AC``) where a task names the skill."""
    from omniact_sdk.plugins import PluginHost

    return {alias.lower(): skill.name.lower() for skill in PluginHost(strict=False).skills() for alias in skill.aliases}


def norm(text: Any) -> str:
    """Case- and separator-insensitive text: 'Living-Room_Light' -> 'living room light'."""
    return " ".join(re.sub(r"[\s_\-./']+", " ", str(text).lower()).split())


def skill_key(name: str) -> str:
    key = name.strip().lower()
    return skill_aliases().get(key, key)


@dataclass(frozen=True)
class CallRecord:
    """One answered call: the step it ran in, the skill, its parameters and result."""

    step: int
    skill: str
    params: Mapping[str, Any] = field(default_factory=dict)
    code: str = "OK"
    data: Mapping[str, Any] = field(default_factory=dict)
    message: str = ""

    @classmethod
    def from_any(cls, value: Union["CallRecord", Mapping[str, Any]], step: int = 0) -> "CallRecord":
        """A CallRecord, a ``CallOutcome.model_dump()`` (call/result) or a flat dict."""
        if isinstance(value, CallRecord):
            return value
        v = to_plain(value)
        if "call" in v and "result" in v:
            call, result = v["call"] or {}, v["result"] or {}
            return cls(step=int(v.get("step", step) or step), skill=str(call.get("action", "")),
                       params=dict(call.get("parameters") or {}), code=str(result.get("code", "")),
                       data=dict(result.get("data") or {}), message=str(result.get("message", "")))
        return cls(step=int(v.get("step", step) or step), skill=str(v.get("skill") or v.get("action", "")),
                   params=dict(v.get("params") or v.get("parameters") or {}), code=str(v.get("code", "OK")),
                   data=dict(v.get("data") or {}), message=str(v.get("message", "")))


def to_plain(value: Any) -> Any:
    """Pydantic models (and enums inside them) as JSON-like dicts."""
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    if isinstance(value, Mapping):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    return getattr(value, "value", value) if type(value).__module__ != "builtins" else value


def load_run(run_dir: Union[str, Path]) -> dict[str, Any]:
    """``run.json`` with the step records under ``"steps"``: what :func:`evaluate` takes as ``run``."""
    path = Path(run_dir) / "run.json"
    meta = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    return {**meta, "steps": read_steps(run_dir)}


def calls_from_steps(steps: Iterable[Mapping[str, Any]]) -> list[CallRecord]:
    out = []
    for i, step in enumerate(steps, 1):
        number = int(step.get("step_number") or i)
        for outcome in step.get("outcomes") or []:
            out.append(CallRecord.from_any(outcome, step=number))
    return out


def spoken_from_calls(calls: Sequence[CallRecord], final_report: Optional[str] = None) -> list[str]:
    """What the robot said: messages of answered ``speak`` calls, then the final report."""
    said = [str(c.params.get("message", "")) for c in calls if skill_key(c.skill) == "speak" and c.code == "OK"]
    said = [s for s in said if s.strip()]
    if final_report and final_report.strip() and final_report not in said:
        said.append(final_report)
    return said
