"""Home Assistant's MQTT templates, rendered with a real Jinja2 sandbox.

Home Assistant evaluates ``*_template`` options with Jinja2; devices ship
templates such as ``{{ value_json.POWER }}``, ``{{ value | int * 10 }}`` or
``{"state": "{{ value }}"}``. They are compiled once when the discovery
config arrives (a syntax error rejects the config with the reason) and
rendered in an :class:`ImmutableSandboxedEnvironment`, so a template from the
network can read its variables but cannot call into Python or change anything.
Only the handful of Home Assistant's own filters that device templates use
are added (``to_json``, ``from_json``, ``iif``, ``is_defined``, ``multiply``,
``bitwise_and``, ``bitwise_or``).
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Any, Optional

__all__ = ["Template", "TemplateError", "compile_template"]


class TemplateError(ValueError):
    """A template that does not compile, or failed while rendering."""


def _iif(value: Any, if_true: Any = True, if_false: Any = False, if_none: Any = None) -> Any:
    if value is None and if_none is not None:
        return if_none
    return if_true if value else if_false


def _multiply(value: Any, amount: Any) -> Any:
    """Home Assistant's ``multiply`` filter (Shelly's published templates use it)."""
    return float(value) * float(amount)


@lru_cache(maxsize=1)
def _env() -> Any:
    try:
        from jinja2.sandbox import ImmutableSandboxedEnvironment
    except ImportError as exc:  # a dependency of omniact-iot-mqtt
        raise ImportError("jinja2 is missing; reinstall with: pip install omniact-iot-mqtt") from exc
    env = ImmutableSandboxedEnvironment(autoescape=False, keep_trailing_newline=False)

    def is_defined(value: Any) -> Any:
        from jinja2 import Undefined

        if isinstance(value, Undefined):
            raise TemplateError("value is undefined")
        return value

    env.filters.update(to_json=lambda v: json.dumps(v), from_json=lambda v: json.loads(v), iif=_iif,
                       is_defined=is_defined, multiply=_multiply, bitwise_and=lambda a, b: int(a) & int(b),
                       bitwise_or=lambda a, b: int(a) | int(b))
    env.globals.update(iif=_iif, float=float, int=int, bool=bool, str=str)
    return env


class Template:
    """One compiled template. ``render(**variables)`` returns the text, or
    None when it rendered to nothing (a key the payload does not carry)."""

    def __init__(self, source: str) -> None:
        from jinja2 import TemplateSyntaxError

        self.source = source
        try:
            self._tpl = _env().from_string(source)
        except TemplateSyntaxError as exc:
            raise TemplateError(f"template {source!r} does not compile: {exc}") from None

    def render(self, **variables: Any) -> Optional[str]:
        from jinja2 import TemplateError as JinjaError

        try:
            text = self._tpl.render(**variables)
        except (JinjaError, TemplateError, TypeError, ValueError, ArithmeticError) as exc:
            raise TemplateError(f"template {self.source!r}: {exc}") from None
        text = text.strip()
        return text if text else None

    def render_value(self, payload: bytes | str) -> Optional[str]:
        """A state or availability template: ``value`` is the payload text,
        ``value_json`` the parsed JSON (absent when it is not JSON)."""
        text = payload.decode("utf-8", "replace") if isinstance(payload, bytes) else payload
        variables: dict[str, Any] = {"value": text}
        try:
            variables["value_json"] = json.loads(text)
        except ValueError:
            pass
        return self.render(**variables)

    def __repr__(self) -> str:
        return f"Template({self.source!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Template) and other.source == self.source

    def __hash__(self) -> int:
        return hash(self.source)


def compile_template(source: Any) -> Optional[Template]:
    """A :class:`Template` for a config value; None when unset or the identity
    template (``{{ value }}``), which means: the raw payload."""
    if source is None:
        return None
    if not isinstance(source, str):
        raise TemplateError(f"template must be a string, got {type(source).__name__}")
    if source.strip().replace(" ", "") in ("", "{{value}}"):
        return None
    return Template(source)
