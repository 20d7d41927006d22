"""Score one run of a task from recorded data: pure functions, no simulator.

``evaluate(task, run, oracle, device_states, tool_calls, spoken)`` returns a
:class:`TaskScore`: ``e2e`` (every sub-task and every end condition holds),
``sub`` (the fraction of sub-tasks done) and per-check details. World facts come
from the oracle and the device states, never from the plan; the spoken report
is checked against them.
"""

from __future__ import annotations

import math
import re
from typing import Any, Mapping, Optional, Sequence, Union

from pydantic import BaseModel, ConfigDict, Field

from .records import CallRecord, calls_from_steps, norm, skill_key, spoken_from_calls, to_plain
from .schema import (BaseAt, CallMade, DeviceState, GripperEmpty, ObjectAt, SpokenFact, SpokenMentions,
                     SpokenPresence, Task)

__all__ = ["CheckResult", "SubTaskScore", "TaskScore", "evaluate", "find_device"]


class CheckResult(BaseModel):
    model_config = ConfigDict(extra="forbid")

    type: str
    passed: bool
    why: str
    step: Optional[int] = None  # the step whose call is the evidence (call checks)


class SubTaskScore(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str
    passed: bool
    checks: list[CheckResult]


class TaskScore(BaseModel):
    """How one run of one task went, as a person would tick it off."""

    model_config = ConfigDict(extra="forbid")

    task_id: str
    e2e: bool
    sub: float = Field(ge=0.0, le=1.0)
    subtasks: list[SubTaskScore]
    success: list[CheckResult] = Field(default_factory=list)
    outcome: Optional[str] = None  # the loop's outcome, for the record (not scored)

    @property
    def details(self) -> list[str]:
        """One line per failed check."""
        out = [f"{s.name}: {c.why}" for s in self.subtasks for c in s.checks if not c.passed]
        return out + [f"end: {c.why}" for c in self.success if not c.passed]


class _Facts:
    """The recorded data of one run, normalised."""

    def __init__(self, oracle: Any, devices: Any, calls: Sequence[CallRecord], spoken: Sequence[str],
                 history: Sequence[Any]) -> None:
        self.oracle: dict[str, Any] = to_plain(oracle) if oracle is not None else {}
        self.history = [to_plain(h) for h in history]
        self.devices = {norm(k): dict(v) for k, v in (to_plain(devices) or {}).items()}
        self.calls = list(calls)
        self.spoken = [s for s in spoken if s and s.strip()]


def evaluate(task: Task, run: Any = None, oracle_state: Any = None,
             device_states: Optional[Mapping[str, Mapping[str, Any]]] = None,
             tool_calls: Optional[Sequence[Union[CallRecord, Mapping[str, Any]]]] = None,
             spoken: Union[str, Sequence[str], None] = None, *, oracle_history: Sequence[Any] = ()) -> TaskScore:
    """Score ``task`` for one run.

    ``run``: the run's ``run.json`` dict (optionally with ``"steps"``, the
    records of ``steps.jsonl``) or None. ``oracle_state``: the final
    ``OracleState`` (or its dict). ``device_states``: normalised device
    snapshots by name (:func:`omniact_bench.tasks.setup.snapshot_devices`).
    ``tool_calls``: answered calls (``CallRecord``, ``CallOutcome`` dumps with a
    ``step``); None: taken from ``run["steps"]``. ``spoken``: what the robot
    said; None: the messages of OK ``speak`` calls plus ``run["final_report"]``.
    ``oracle_history``: oracle snapshots taken during the run (for ``base_at``
    with ``ever``).
    """
    info: dict[str, Any] = to_plain(run) if run is not None else {}
    if tool_calls is None:
        calls = calls_from_steps(info.get("steps") or [])
    else:
        calls = [CallRecord.from_any(c) for c in tool_calls]
    if spoken is None:
        said = spoken_from_calls(calls, info.get("final_report"))
    else:
        said = [spoken] if isinstance(spoken, str) else list(spoken)
    facts = _Facts(oracle_state, device_states, calls, said, oracle_history)
    floor = 0
    subtasks = []
    for sub in task.subtasks:
        checks = [_check(p, facts, floor if task.ordered else 0) for p in sub.check]
        passed = all(c.passed for c in checks)
        if passed:
            steps = [c.step for c in checks if c.step is not None]
            floor = max([floor, *steps])
        subtasks.append(SubTaskScore(name=sub.name, passed=passed, checks=checks))
    success = [_check(p, facts, 0) for p in task.success]
    done = sum(s.passed for s in subtasks)
    e2e = done == len(subtasks) and all(c.passed for c in success)
    return TaskScore(task_id=task.id, e2e=e2e, sub=done / len(subtasks), subtasks=subtasks,
                     success=success, outcome=info.get("outcome"))


def _check(p: Any, facts: _Facts, floor: int) -> CheckResult:
    fn = _CHECKS[type(p)]
    passed, why, step = fn(p, facts, floor)
    return CheckResult(type=p.type, passed=passed, why=why, step=step)


# -- world state ----------------------------------------------------------------------------


def _instances(oracle: Mapping[str, Any], name: str) -> dict[str, Mapping[str, Any]]:
    """Objects called ``name``, or of class ``name`` ("bowl", "bowls")."""
    objects = oracle.get("objects") or {}
    key = name.strip().lower().replace(" ", "_")
    if key in objects:
        return {key: objects[key]}
    for kind in (key, key[:-1] if key.endswith("s") else key):
        found = {n: o for n, o in objects.items() if str(o.get("kind", "")).lower() == kind}
        if found:
            return found
    return {}


def _object_at(p: ObjectAt, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    found = _instances(facts.oracle, p.object)
    if not found:
        return False, f"no object {p.object!r} in the world state", None
    wanted = {w.lower() for w in p.at}
    where = {n: str(o.get("location", "")) for n, o in found.items()}
    inside = {n: loc.lower() in wanted for n, loc in where.items()}
    ok = not any(inside.values()) if p.negate else all(inside.values())
    places = ", ".join(f"{n} in {loc}" for n, loc in where.items())
    rel = "in none of" if p.negate else "in"
    return ok, f"{p.object} {rel} {'/'.join(p.at)}: {'yes' if ok else 'no'} ({places})", None


def _gripper_empty(p: GripperEmpty, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    g = facts.oracle.get("gripper")
    if g is None:
        return False, "the world state has no gripper", None
    held = g.get("holding")
    return held is None, "gripper empty" if held is None else f"gripper still holds {held}", None


def _base_at(p: BaseAt, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    want = norm(p.place)
    states = ([*facts.history, facts.oracle] if p.ever else [facts.oracle])
    places = [norm((s.get("base") or {}).get("place") or "") for s in states]
    if not any(s.get("base") for s in states):
        return False, "the world state has no base", None
    ok = want in places
    final = (facts.oracle.get("base") or {}).get("place")
    when = "at some point" if p.ever else "at the end"
    return ok, f"base at {p.place} {when}: {'yes' if ok else 'no'} (ends at {final or 'no named place'})", None


# -- devices ------------------------------------------------------------------------------------


def find_device(devices: Mapping[str, Any], name: str) -> Optional[str]:
    """The key of ``name`` among normalised device names: exact, else a unique
    one whose words include all of ``name``'s."""
    want = norm(name)
    if want in devices:
        return want
    words = set(want.split())
    hits = [k for k in devices if words <= set(k.split())]
    return hits[0] if len(hits) == 1 else None


def _num(v: Any) -> Optional[float]:
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, str):
        m = re.fullmatch(r"\s*(-?\d+(?:\.\d+)?)\s*(?:%|°c|°|c|degrees)?\s*", v.lower())
        return float(m.group(1)) if m else None
    return None


def _equal(actual: Any, expected: Any) -> bool:
    a, e = _num(actual), _num(expected)
    if a is not None and e is not None:
        return math.isclose(a, e, abs_tol=1e-6)
    if isinstance(expected, bool) or isinstance(actual, bool):
        return actual is expected or (isinstance(actual, str) and norm(actual) == str(expected).lower())
    if expected is None or actual is None:
        return expected is None and actual is None
    return norm(actual) == norm(expected)


def _compare(actual: Any, op: str, expected: Any) -> bool:
    if op == "eq":
        return _equal(actual, expected)
    if op == "ne":
        return not _equal(actual, expected)
    if op == "in":
        return any(_equal(actual, e) for e in expected)
    a, e = _num(actual), _num(expected)
    if a is None or e is None:
        return False
    return {"ge": a >= e - 1e-9, "gt": a > e, "le": a <= e + 1e-9, "lt": a < e}[op]


_OPS = {"eq": "=", "ne": "!=", "ge": ">=", "gt": ">", "le": "<=", "lt": "<", "in": "in"}


def _device(p: DeviceState, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    key = find_device(facts.devices, p.device)
    if key is None:
        return False, f"no state recorded for device {p.device!r} (have: {', '.join(facts.devices) or 'none'})", None
    state = facts.devices[key]
    if p.attribute not in state:
        return False, f"{p.device} has no attribute {p.attribute!r} (has: {', '.join(state)})", None
    actual = state[p.attribute]
    ok = _compare(actual, p.op, p.value)
    return ok, f"{p.device} {p.attribute} {_OPS[p.op]} {p.value}: {'yes' if ok else 'no'} (is {actual})", None


# -- calls ---------------------------------------------------------------------------------------


def _matches(actual: Any, expected: Any) -> bool:
    if isinstance(expected, list):
        return any(_matches(actual, e) for e in expected)
    if isinstance(expected, str) and _num(expected) is None:
        return actual is not None and norm(expected) in norm(actual)
    return _equal(actual, expected)


def _call_matches(c: CallRecord, p: CallMade) -> bool:
    if skill_key(c.skill) != skill_key(p.skill) or c.code.upper() != p.code.upper():
        return False
    return (all(_matches(c.params.get(k), v) for k, v in p.params.items())
            and all(_matches(c.data.get(k), v) for k, v in p.data.items()))


def _describe(p: CallMade) -> str:
    args = ", ".join(f"{k}={v!r}" for k, v in {**p.params, **{f"data.{k}": v for k, v in p.data.items()}}.items())
    return f"{p.skill}({args}) -> {p.code}"


def _call(p: CallMade, facts: _Facts, floor: int) -> tuple[bool, str, Optional[int]]:
    hits = [c for c in facts.calls if c.step >= floor and _call_matches(c, p)]
    if len(hits) >= p.min_count:
        step = hits[p.min_count - 1].step
        return True, f"{_describe(p)}: step {step}", step
    earlier = [c for c in facts.calls if _call_matches(c, p)]
    if len(earlier) >= p.min_count:
        return False, f"{_describe(p)}: only before step {floor} (out of order)", None
    same = [c for c in facts.calls if skill_key(c.skill) == skill_key(p.skill)]
    seen = "; ".join(f"step {c.step}: {c.code} {dict(c.params)}" for c in same[-3:]) or "never called"
    return False, f"{_describe(p)}: not found ({seen})", None


# -- the spoken report ------------------------------------------------------------------------------

_NEGATION = re.compile(r"\b(not|no|never|none|nothing|isn't|aren't|wasn't|weren't|missing|gone|absent|nowhere|"
                       r"cannot|can't|couldn't|unable|didn't|won't|without|unlikely)\b|n't\b")
_SENTENCE = re.compile(r"(?<=[.!?;])\s+|\s+but\s+")


def _sentences(text: str) -> list[str]:
    return [s.strip().lower() for s in _SENTENCE.split(text) if s.strip()]


def _mentions(sentence: str, names: Sequence[str]) -> bool:
    for n in names:
        words = r"[\s_-]+".join(re.escape(w) for w in n.lower().replace("_", " ").split())
        if words and re.search(rf"\b{words}(?:e?s)?\b", sentence):
            return True
    return False


# A sentence says where something is (or that it is seen), not merely names it:
# "take an umbrella if rain is forecast" (a checklist read aloud) is no claim.
_PRESENCE = re.compile(r"\b(?:at|in|into|on|onto|inside|there|here|visible|find|found|locate|located|see|saw|"
                       r"seen|missing|gone|spotted|by|near|beside|next to|one|none)\b")


def _claims(spoken: Sequence[str], names: Sequence[str], *, presence: bool = False) -> set[bool]:
    """The polarities of the sentences that mention one of ``names`` (with
    ``presence``: only those that say whether it is there)."""
    return {not _NEGATION.search(s) for text in spoken for s in _sentences(text)
            if _mentions(s, names) and (not presence or _PRESENCE.search(s))}


def _spoken_presence(p: SpokenPresence, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    if not facts.spoken:
        return False, "nothing was said", None
    found = _instances(facts.oracle, p.object)
    if not found:
        return False, f"no object {p.object!r} in the world state", None
    names = {p.object, *p.aliases, *(str(o.get("kind", "")) for o in found.values()), *found}
    names = {n for n in names if n}
    wanted = {w.lower() for w in p.at}
    # A class name ("the bowls") means every instance, as in object_at.
    truth = all(str(o.get("location", "")).lower() in wanted for o in found.values())
    claims = _claims(facts.spoken, sorted(names), presence=True)
    fact = f"the {p.object} is {'' if truth else 'not '}at {'/'.join(p.at)}"
    if not claims:
        return False, f"the report does not mention the {p.object} ({fact})", None
    if len(claims) > 1:
        return False, f"the report both affirms and denies the {p.object} ({fact})", None
    said = next(iter(claims))
    ok = said == truth
    return ok, f"{fact}; the report says it is {'' if said else 'not '}there", None


def _latest_ok(facts: _Facts, skill: str) -> Optional[CallRecord]:
    hits = [c for c in facts.calls if skill_key(c.skill) == skill_key(skill) and c.code.upper() == "OK"]
    return hits[-1] if hits else None


def _spoken_fact(p: SpokenFact, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    if not facts.spoken:
        return False, "nothing was said", None
    call = _latest_ok(facts, p.skill)
    if call is None:
        return False, f"no OK {p.skill} call to take the fact from", None
    found, value = _path(call.data, p.field)
    if not found:
        return False, f"{p.skill} returned no {p.field!r}", None
    if isinstance(value, bool):
        if not p.topic:
            return False, f"{p.field} is a yes/no fact: give 'topic' words to find it in the report", None
        claims = _claims(facts.spoken, p.topic)
        if not claims:
            return False, f"the report says nothing about {'/'.join(p.topic)} ({p.field} = {value})", None
        ok = claims == {value}
        said = "contradicts itself" if len(claims) > 1 else f"says {next(iter(claims))}"
        return ok, f"{p.skill} {p.field} = {value}; the report {said}", None
    text = " ".join(facts.spoken).lower()
    n = _num(value)
    if n is not None:
        numbers = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", text)]
        ok = any(math.isclose(x, n, abs_tol=0.05 + 0.005 * abs(n)) for x in numbers)
    else:
        ok = _covers(norm(text), norm(value))
    return ok, f"{p.skill} {p.field} = {value!r}: {'mentioned' if ok else 'not mentioned'} in the report", None


def _path(data: Any, path: str) -> tuple[bool, Any]:
    """``"hits.0.title"`` inside a result's data."""
    node = data
    for part in path.split("."):
        if isinstance(node, Mapping) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return False, None
    return True, node


def _covers(text: str, value: str) -> bool:
    """``value`` is in ``text``, or (longer values, which reports shorten) most of its words are."""
    if value in text:
        return True
    words = [w for w in value.split() if len(w) >= 3]
    if len(words) < 4:
        return False
    have = set(text.split())
    return sum(w in have for w in words) >= 0.75 * len(words)


def _spoken_mentions(p: SpokenMentions, facts: _Facts, floor: int) -> tuple[bool, str, None]:
    if not facts.spoken:
        return False, "nothing was said", None
    text = norm(" ".join(facts.spoken))
    missing = [w for w in p.all if norm(w) not in text]
    any_ok = not p.any or any(norm(w) in text for w in p.any)
    ok = not missing and any_ok
    parts = []
    if missing:
        parts.append(f"missing {', '.join(missing)}")
    if not any_ok:
        parts.append(f"none of {', '.join(p.any)}")
    return ok, "the report mentions what it must" if ok else "the report: " + "; ".join(parts), None


_CHECKS: dict[type, Any] = {
    ObjectAt: _object_at, GripperEmpty: _gripper_empty, BaseAt: _base_at, DeviceState: _device, CallMade: _call,
    SpokenPresence: _spoken_presence, SpokenFact: _spoken_fact, SpokenMentions: _spoken_mentions,
}
