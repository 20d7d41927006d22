"""Load a task suite from JSON (stdlib), or TOML (stdlib ``tomllib``), with
errors that name the file, the task and the field."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any, Optional, Union

from pydantic import ValidationError

from omniact_sdk.errors import OmniActError
from .schema import Suite

__all__ = ["DEFAULT_SUITE", "SuiteError", "load_suite", "parse_suite"]

DEFAULT_SUITE = "suite_default.json"


class SuiteError(OmniActError, ValueError):
    """A suite file is missing or wrong; the message says where and what."""


def load_suite(path: Optional[Union[str, Path]] = None) -> Suite:
    """The suite in ``path`` (``.json`` or ``.toml``); None: the shipped 40-task suite."""
    if path is None:
        source = resources.files(__package__).joinpath("data", DEFAULT_SUITE)
        return parse_suite(json.loads(source.read_text(encoding="utf-8")), where=f"(built-in) {DEFAULT_SUITE}")
    p = Path(path)
    if not p.is_file():
        raise SuiteError(f"suite file {str(p)!r} not found; pass a .json or .toml suite (format: docs/tasks.md)")
    text = p.read_text(encoding="utf-8")
    try:
        if p.suffix.lower() == ".toml":
            import tomllib

            raw: Any = tomllib.loads(text)
        else:
            raw = json.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:  # JSONDecodeError and TOMLDecodeError are ValueErrors
        raise SuiteError(f"{p}: not valid {p.suffix.lstrip('.').upper() or 'JSON'}: {exc}") from None
    return parse_suite(raw, where=str(p))


def parse_suite(raw: Any, where: str = "suite") -> Suite:
    try:
        return Suite.model_validate(raw)
    except ValidationError as exc:
        raise SuiteError(f"{where}: {_explain(exc, raw)}") from None


def _explain(exc: ValidationError, raw: Any) -> str:
    """Pydantic's errors with task ids in place of list indices."""
    lines = []
    for err in exc.errors()[:8]:
        loc = list(err["loc"])
        label = _label(loc, raw)
        lines.append(f"{label}: {err['msg']}")
    more = exc.error_count() - len(lines)
    if more > 0:
        lines.append(f"... and {more} more error(s)")
    return "; ".join(lines)


def _label(loc: list[Any], raw: Any) -> str:
    parts: list[str] = []
    node = raw
    for i, key in enumerate(loc):
        name = str(key)
        if isinstance(node, list) and isinstance(key, int) and key < len(node):
            item = node[key]
            ident = item.get("id") or item.get("name") if isinstance(item, dict) else None
            parts.append(f"[{ident}]" if ident and loc[i - 1:i] in (["tasks"], ["subtasks"]) else f"[{key}]")
            node = item
            continue
        parts.append(("." if parts else "") + name)
        node = node.get(key) if isinstance(node, dict) else None
    return "".join(parts) or "suite"
