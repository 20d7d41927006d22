"""What kind of value each skill parameter takes, read from its JSON schema,
and which names of the world can fill it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional

from ...nlu.entities import names_of

if TYPE_CHECKING:
    from ...skills import Skill

# Which world lists fill a text parameter, by parameter name. A skill can say it
# explicitly with Field(json_schema_extra={"vocabulary": "places"}).
FIELD_VOCABULARY: dict[str, tuple[str, ...]] = {
    "device": ("devices",),
    "device_name": ("devices",),
    "item_name": ("objects",),
    "item": ("objects",),
    "object": ("objects",),
    "object_name": ("objects",),
    "with_item": ("objects",),
    "source": ("containers", "places", "objects"),
    "target": ("containers", "places", "objects"),
    "target_location": ("places",),
    "destination": ("places",),
    "place": ("places", "containers"),
    "room": ("places",),
    "area": ("places",),
    "recipient": ("agents",),
}


@dataclass(frozen=True)
class FieldSpec:
    """One parameter: ``kind`` is enum | integer | number | boolean | text."""

    name: str
    kind: str
    required: bool = False
    enum: tuple[Any, ...] = ()
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    vocabulary: tuple[str, ...] = ()
    description: str = ""
    has_default: bool = False
    #: The parameter means something only with these values of another (``{"action": ("play",)}``).
    only_with: dict[str, tuple[Any, ...]] = field(default_factory=dict)


@dataclass
class SkillFields:
    skill: "Skill"
    fields: dict[str, FieldSpec] = field(default_factory=dict)


def _resolve(prop: dict[str, Any], defs: dict[str, Any]) -> dict[str, Any]:
    if "$ref" in prop:
        ref = prop["$ref"].rsplit("/", 1)[-1]
        merged = dict(defs.get(ref, {}))
        merged.update({k: v for k, v in prop.items() if k != "$ref"})
        return _resolve(merged, defs)
    for key in ("anyOf", "oneOf"):
        if key in prop:
            options = [_resolve(p, defs) for p in prop[key] if p.get("type") != "null"]
            if len(options) == 1:
                merged = dict(options[0])
                merged.update({k: v for k, v in prop.items() if k not in (key,)})
                return merged
            enums = [v for p in options for v in p.get("enum", [p["const"]] if "const" in p else [])]
            if enums and all("enum" in p or "const" in p for p in options):
                return {**{k: v for k, v in prop.items() if k != key}, "enum": enums}
            types = {p.get("type") for p in options}
            if types <= {"integer", "number"}:
                return {**{k: v for k, v in prop.items() if k != key}, "type": "number"}
            return {**{k: v for k, v in prop.items() if k != key}, "type": "string"}
    if "const" in prop and "enum" not in prop:
        return {**prop, "enum": [prop["const"]]}
    return prop


def vocabulary_for(name: str, prop: Optional[dict[str, Any]] = None) -> tuple[str, ...]:
    hint = (prop or {}).get("vocabulary")
    if isinstance(hint, str):
        return (hint,)
    if isinstance(hint, (list, tuple)):
        return tuple(str(h) for h in hint)
    return FIELD_VOCABULARY.get(name, ())


def resolve_vocabulary(vocabulary: tuple[str, ...], world: "Mapping[str, Any]") -> tuple[str, ...]:
    """World keys a vocabulary names. ``"light_devices|devices"`` means the specific
    list when a plugin publishes it, plus the names of the general list that no
    sibling list (``*_devices``) classifies: names a deployment file adds stay
    usable, and a light is never offered the audio player."""
    out: list[str] = []
    for item in vocabulary:
        options = [k.strip() for k in item.split("|") if k.strip()]
        present = [k for k in options if world.get(k)]
        for key in present or options[-1:]:
            if key not in out:
                out.append(key)
    return tuple(out)


def excluded_names(vocabulary: tuple[str, ...], world: "Mapping[str, Any]") -> dict[str, set[str]]:
    """For each general key of ``"specific|general"`` items: the names (lower case)
    a sibling of the specific key classifies, which the general key must not offer.
    With no specific list at all ("switch_devices" where no plug was discovered), every
    name a sibling classifies is excluded: a switch is never offered the air conditioner."""
    out: dict[str, set[str]] = {}
    for item in vocabulary:
        options = [k.strip() for k in item.split("|") if k.strip()]
        if len(options) < 2 or "_" not in options[0]:
            continue
        suffix = options[0].split("_", 1)[1]
        siblings = [k for k in world if k.endswith("_" + suffix) and k != options[0]]
        mine = {n.strip().lower() for e in world.get(options[0], []) for n in str(e).split("|")}
        names = {n.strip().lower() for k in siblings for e in world.get(k, []) for n in str(e).split("|")}
        out[options[-1]] = names - mine
    return out


def offered_entries(vocabulary: tuple[str, ...], world: "Mapping[str, Any]") -> list[tuple[str, str]]:
    """(world key, entry) for every name a slot of ``vocabulary`` is offered: its lists, less the
    names a sibling list classifies (``excluded_names``)."""
    excluded = excluded_names(vocabulary, world)
    out = []
    for key in resolve_vocabulary(vocabulary, world):
        for entry in world.get(key, []):
            names = names_of(str(entry))
            if names and names[0].lower() not in excluded.get(key, ()):
                out.append((key, entry))
    return out


def has_devices(specs: "Mapping[str, FieldSpec]", world: "Mapping[str, Any]") -> bool:
    """A skill with a ``device`` name slot has at least one device of its kind in this world."""
    spec = specs.get("device")
    if spec is None or spec.kind != "text" or not spec.vocabulary:
        return True
    return bool(offered_entries(spec.vocabulary, world))


def skill_fields(skill: "Skill") -> dict[str, FieldSpec]:
    """Every parameter of ``skill`` as a :class:`FieldSpec`."""
    schema = skill.Params.model_json_schema()
    defs = schema.get("$defs", {})
    required = set(schema.get("required", []))
    model_fields = getattr(skill.Params, "model_fields", {})
    out: dict[str, FieldSpec] = {}
    for name, raw in (schema.get("properties") or {}).items():
        prop = _resolve(raw, defs)
        if "enum" in prop:
            kind = "enum"
        else:
            kind = {"integer": "integer", "number": "number", "boolean": "boolean"}.get(prop.get("type", ""), "text")
        info = model_fields.get(name)
        out[name] = FieldSpec(
            name=name,
            kind=kind,
            required=name in required,
            enum=tuple(prop.get("enum", ())),
            minimum=prop.get("minimum", prop.get("exclusiveMinimum")),
            maximum=prop.get("maximum", prop.get("exclusiveMaximum")),
            vocabulary=vocabulary_for(name, prop) if kind == "text" else (),
            description=str(prop.get("description", "")),
            has_default=bool(info is not None and not info.is_required()),
            only_with={k: tuple(v) for k, v in (raw.get("only_with") or prop.get("only_with") or {}).items()},
        )
    return out
