"""Strict JSON schema for anything a model must fill in.

OpenAI-style strict mode (and most grammar-constrained decoders) want every
object closed (``additionalProperties: false``) and every property listed in
``required``; optional values are expressed as a union with ``null`` instead.
"""

from __future__ import annotations

import copy
from typing import Any

# Keywords that strict decoders reject or that carry no meaning for the model.
_DROP_KEYS = ("default", "title")


def to_strict_schema(schema: dict[str, Any]) -> dict[str, Any]:
    """Return a strict copy of a JSON schema (pydantic ``model_json_schema`` output)."""
    return _strict(copy.deepcopy(schema), top=True)


def _strict(node: Any, *, top: bool = False) -> Any:
    if isinstance(node, list):
        return [_strict(item) for item in node]
    if not isinstance(node, dict):
        return node
    for key in _DROP_KEYS:
        # A property literally named "title" lives under "properties", not here.
        if key in node and not (key == "title" and top):
            node.pop(key)
    for key in ("$defs", "definitions", "properties"):
        if key in node and isinstance(node[key], dict):
            node[key] = {name: _strict(sub) for name, sub in node[key].items()}
    for key in ("items", "additionalItems", "not"):
        if key in node:
            node[key] = _strict(node[key])
    for key in ("anyOf", "oneOf", "allOf", "prefixItems"):
        if key in node:
            node[key] = _strict(node[key])
    if node.get("type") == "object" or "properties" in node:
        props = node.setdefault("properties", {})
        required = list(node.get("required", []))
        for name in props:
            if name not in required:
                required.append(name)
                props[name] = _nullable(props[name])
        node["required"] = required
        node["additionalProperties"] = False
    return node


def _nullable(prop: dict[str, Any]) -> dict[str, Any]:
    """An optional property becomes required-but-nullable in strict mode."""
    if _accepts_null(prop):
        return prop
    return {"anyOf": [prop, {"type": "null"}]}


def _accepts_null(prop: dict[str, Any]) -> bool:
    if prop.get("type") == "null":
        return True
    if isinstance(prop.get("type"), list) and "null" in prop["type"]:
        return True
    return any(_accepts_null(p) for p in prop.get("anyOf", []) if isinstance(p, dict))


def is_strict(schema: Any) -> bool:
    """True when every object node in ``schema`` is closed and fully required."""
    if isinstance(schema, list):
        return all(is_strict(s) for s in schema)
    if not isinstance(schema, dict):
        return True
    if schema.get("type") == "object" or "properties" in schema:
        props = schema.get("properties", {})
        if schema.get("additionalProperties") is not False:
            return False
        if set(schema.get("required", [])) != set(props):
            return False
    return all(is_strict(v) for k, v in schema.items() if k not in ("required", "enum", "const"))
