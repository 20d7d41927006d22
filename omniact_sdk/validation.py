"""Planner output -> calls that may run. Nothing invalid gets past here.

Errors are collected (not just the first) and rendered as text a model can act
on: the unknown skill with its nearest names, the missing, extra or ill-typed
parameter with its path.
"""

from __future__ import annotations

import json
import typing
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional

from pydantic import BaseModel, ValidationError

from .actions import ActionType, PlannerStep, SkillCall
from .errors import OmniActError

if TYPE_CHECKING:
    from .skills import Skill, SkillRegistry

MAX_RAW_CHARS = 64 * 1024  # a planner answer longer than this is refused unread
_MAX_SHOWN = 80  # characters of an offending value echoed back


@dataclass(frozen=True)
class StepIssue:
    """One problem with a planner answer. ``path`` is like ``next_step[1].parameters.brightness``."""

    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


class StepValidationError(OmniActError, ValueError):
    """The planner answer cannot run. ``issues`` lists every problem found."""

    def __init__(self, issues: list[StepIssue]) -> None:
        self.issues = issues
        super().__init__(self.feedback())

    def feedback(self) -> str:
        lines = ["The step was not executed because it is invalid:"]
        lines += [f"- {issue}" for issue in self.issues]
        lines.append("Answer again with one JSON object that fixes these problems.")
        return "\n".join(lines)


@dataclass(frozen=True)
class BoundCall:
    """A call that passed validation: the skill and its parsed parameters."""

    skill: "Skill"
    params: BaseModel
    call: SkillCall

    @property
    def name(self) -> str:
        return self.skill.name


@dataclass(frozen=True)
class ValidatedStep:
    step: PlannerStep
    calls: list[BoundCall] = field(default_factory=list)

    @property
    def is_final(self) -> bool:
        return self.step.is_final


def _clip(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


def _loc(prefix: str, loc: tuple[Any, ...]) -> str:
    path = prefix
    for part in loc:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path


def _pydantic_issues(prefix: str, exc: ValidationError) -> list[StepIssue]:
    issues = []
    for err in exc.errors(include_url=False, include_input=False)[:20]:
        msg = err.get("msg", "invalid")
        if err.get("type") == "extra_forbidden":
            msg = "unexpected parameter (not in the skill's schema)"
        elif err.get("type") == "missing":
            msg = "required parameter is missing"
        issues.append(StepIssue(_loc(prefix, tuple(err.get("loc", ()))), msg))
    return issues


def parse_json(raw: Any) -> Any:
    """Decode a planner answer. Accepts a dict or a JSON string; raises StepValidationError."""
    if isinstance(raw, (bytes, bytearray)):
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise StepValidationError([StepIssue("", "the answer is not UTF-8 text")]) from None
    if isinstance(raw, str):
        if len(raw) > MAX_RAW_CHARS:
            raise StepValidationError(
                [StepIssue("", f"the answer is {len(raw)} characters; the limit is {MAX_RAW_CHARS}")]
            )
        try:
            return json.loads(raw)
        except RecursionError:
            raise StepValidationError([StepIssue("", "the JSON is nested too deeply")]) from None
        except ValueError as exc:
            raise StepValidationError([StepIssue("", f"the answer is not valid JSON ({exc})")]) from None
    return raw


def _strict_params(model: type[BaseModel], values: dict[str, Any]) -> BaseModel:
    """Parameters validated as the strict JSON schema reads them: JSON types, no
    lax coercion (``true`` is not 1, ``"1e1"`` is not 10.0, ``5`` is not ``"5"``)."""
    try:
        text = json.dumps(values, allow_nan=False)
    except (TypeError, ValueError):  # not JSON (a planner handing Python objects): the lax way
        return model.model_validate(values)
    return model.model_validate_json(text, strict=True)


def _accepts_none(annotation: Any) -> bool:
    if annotation is None or annotation is type(None) or annotation is Any:
        return True
    return any(_accepts_none(arg) for arg in typing.get_args(annotation) if arg is not Ellipsis)


def _drop_nulls_for_defaults(model: type[BaseModel], params: dict[str, Any]) -> dict[str, Any]:
    # Strict schemas make optional fields required-but-nullable; null means "use the default".
    out = dict(params)
    for name, info in model.model_fields.items():
        if name in out and out[name] is None and not info.is_required() and not _accepts_none(info.annotation):
            out.pop(name)
    return out


def validate_step(registry: "SkillRegistry", raw: Any, *, max_calls: int = 8) -> ValidatedStep:
    """Check a planner answer against the registry and bind every call.

    Raises :class:`StepValidationError` listing all problems; returns a
    :class:`ValidatedStep` whose calls are safe to hand to the executor.
    """
    data = parse_json(raw)
    if not isinstance(data, dict):
        raise StepValidationError([StepIssue("", f"expected a JSON object, got {type(data).__name__}")])
    # next_step is checked call by call so that errors carry a plain path
    # (next_step[1].action) instead of pydantic's union branches.
    raw_next = data.get("next_step")
    many = isinstance(raw_next, list)
    raw_calls = raw_next if many else ([] if raw_next is None else [raw_next])
    if len(raw_calls) > max_calls:
        raise StepValidationError([StepIssue("next_step", f"{len(raw_calls)} calls in one step; at most {max_calls}")])
    issues: list[StepIssue] = []
    parsed: list[SkillCall] = []
    try:
        step = PlannerStep.model_validate({k: v for k, v in data.items() if k != "next_step"})
    except ValidationError as exc:
        issues.extend(_pydantic_issues("", exc))
        step = PlannerStep()
    except RecursionError:
        raise StepValidationError([StepIssue("", "the JSON is nested too deeply")]) from None
    for i, raw_call in enumerate(raw_calls):
        prefix = f"next_step[{i}]" if many else "next_step"
        if not isinstance(raw_call, dict):
            issues.append(StepIssue(prefix, f"expected an object with action and parameters, got {type(raw_call).__name__}"))
            continue
        try:
            parsed.append(SkillCall.model_validate(raw_call))
        except ValidationError as exc:
            issues.extend(_pydantic_issues(prefix, exc))
        except RecursionError:
            issues.append(StepIssue(prefix, "the call is nested too deeply"))
    if issues:
        raise StepValidationError(issues)
    step.next_step = (parsed if many else parsed[0]) if raw_calls else None

    calls = step.calls
    if step.needs_human_input and not (step.user_question or "").strip() and not calls:
        raise StepValidationError([StepIssue("user_question", "needs_human_input is true but no question is given")])

    bound: list[BoundCall] = []
    for i, call in enumerate(calls):
        prefix = f"next_step[{i}]" if many else "next_step"
        issue_count = len(issues)
        skill = registry.find(call.action)
        if skill is None:
            near = registry.suggest(call.action)
            hint = f"; closest: {', '.join(near)}" if near else f"; known skills: {', '.join(registry.names())}"
            issues.append(StepIssue(f"{prefix}.action", f"unknown skill {_clip(call.action)}{hint}"))
            continue
        expected = ActionType(skill.action_type)
        if call.action_type is not None and call.action_type is not expected:
            issues.append(
                StepIssue(f"{prefix}.action_type",
                          f"{skill.name} is a {expected.value!r} action, not {call.action_type.value!r}")
            )
        params: Optional[BaseModel] = None
        try:
            params = _strict_params(skill.Params, _drop_nulls_for_defaults(skill.Params, call.parameters))
        except ValidationError as exc:
            issues.extend(_pydantic_issues(f"{prefix}.parameters", exc))
        except RecursionError:
            issues.append(StepIssue(f"{prefix}.parameters", "parameters are nested too deeply"))
        if params is not None and len(issues) == issue_count:
            bound.append(BoundCall(skill=skill, params=params, call=call))
    if issues:
        raise StepValidationError(issues)
    return ValidatedStep(step=step, calls=bound)
