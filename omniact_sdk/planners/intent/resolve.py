"""Slot values -> skill parameters: types from the schema, defaults from the
planner's settings, validation by the registry. What cannot be filled becomes
a question for the user."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional, Union

from ...actions import ActionType, SkillCall
from ...validation import StepValidationError
from .fields import FieldSpec
from .matcher import ClauseMatch
from .text import canonical_quantity, parse_quantity

if TYPE_CHECKING:
    from ...skills import Skill, SkillRegistry


@dataclass
class BoundIntent:
    """A clause turned into one valid call."""

    clause: str
    skill: "Skill"
    call: SkillCall
    context: dict[str, Any] = field(default_factory=dict)  # slots that are not parameters


@dataclass
class Question:
    clause: str
    text: str


class _Unfit(ValueError):
    pass


def _convert(spec: FieldSpec, value: Any, said: str, wildcard: bool) -> Any:
    if spec.kind == "enum":
        for option in spec.enum:
            if str(option).lower() == str(value).lower() or str(option).replace("_", " ") == str(value).lower():
                return option
        choices = ", ".join(map(str, spec.enum))
        raise _Unfit(f"the {spec.name.replace('_', ' ')} \"{said or value}\" is not one of: {choices}")
    if spec.kind in ("integer", "number"):
        number: Optional[float]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            number = float(value)
        else:
            q = parse_quantity(str(value))
            number = q[0] if q else None
        if number is None:
            raise _Unfit(f"\"{said or value}\" is not a number for the {spec.name.replace('_', ' ')}")
        if spec.kind == "integer":
            if not number.is_integer():
                raise _Unfit(f"the {spec.name.replace('_', ' ')} must be a whole number, not {said or value}")
            return int(number)
        return number
    if spec.kind == "boolean":
        if isinstance(value, bool):
            return value
        return str(value).lower() in ("yes", "true", "on", "1")
    text = str(value).strip()
    return canonical_quantity(text) if wildcard else text


def bind(match: ClauseMatch, registry: "SkillRegistry", specs: Mapping[str, FieldSpec],
         defaults: Mapping[str, Any]) -> Union[BoundIntent, Question]:
    """Build and validate the call for one matched clause."""
    skill = match.skill
    assert skill is not None
    params: dict[str, Any] = {}
    context: dict[str, Any] = {}
    for slot, value in match.slots.items():
        spec = specs.get(slot)
        if spec is None:
            context[slot] = value
            continue
        try:
            params[slot] = _convert(spec, value, match.slot_text.get(slot, ""), slot in match.wildcards)
        except _Unfit as exc:
            return Question(match.clause if hasattr(match, "clause") else match.text,
                            f"In \"{match.text}\", {exc}. What should it be?")
    for name, spec in specs.items():
        # "resume the podcast" resumes: the audio type belongs to "play" only.
        if name in params and any(params.get(other) not in allowed for other, allowed in spec.only_with.items()):
            del params[name]
    for name, spec in specs.items():
        if name in params or (spec.has_default and not spec.required):
            continue  # the skill's own default stands (pick_and_place finds where the object is)
        for key in (f"{skill.name}.{name}", name):
            if key in defaults:
                params[name] = defaults[key]
                break
    missing = [s for n, s in specs.items() if s.required and n not in params]
    if missing:
        spec = missing[0]
        what = spec.name.replace("_", " ")
        desc = f" ({spec.description.rstrip('.')})" if spec.description else ""
        return Question(match.text, f"To \"{match.text}\", I need the {what}{desc}. What should it be?")
    raw = {"next_step": {"action": skill.name, "action_type": ActionType(skill.action_type).value,
                         "parameters": params}}
    try:
        registry.validate_step(raw)
    except StepValidationError as exc:
        problems = "; ".join(str(i).replace("next_step.parameters.", "") for i in exc.issues)
        return Question(match.text, f"I understood \"{match.text}\" as {skill.name}, but {problems}. "
                                    "Could you say it differently?")
    call = SkillCall(action=skill.name, action_type=ActionType(skill.action_type), parameters=params,
                     agent=skill.agent)
    return BoundIntent(clause=match.text, skill=skill, call=call, context=context)
