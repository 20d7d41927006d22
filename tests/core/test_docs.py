"""The hook reference cannot drift from the code: every hook spec is documented
in docs/hooks.md with its real signature, and has a docstring."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from omniact_sdk import hookspecs

DOC = Path(__file__).resolve().parents[2] / "docs" / "hooks.md"


def _hooks():
    return {n: f for n, f in inspect.getmembers(hookspecs, inspect.isfunction) if n.startswith("omniact_")}


def _signature(fn) -> str:
    sig = inspect.signature(fn)
    params = ", ".join(f"{p.name}: {p.annotation}" for p in sig.parameters.values())
    return f"{fn.__name__}({params}) -> {sig.return_annotation}"


def test_every_hook_is_documented_with_its_signature():
    text = DOC.read_text()
    documented = set(re.findall(r"^### `(omniact_\w+)\(", text, flags=re.M))
    hooks = _hooks()
    assert documented == set(hooks), f"undocumented: {set(hooks) - documented}, stale: {documented - set(hooks)}"
    for fn in hooks.values():
        assert f"### `{_signature(fn)}`" in text, f"docs/hooks.md has a wrong signature for {fn.__name__}"


def test_every_hook_has_a_docstring_naming_its_parameters():
    for name, fn in _hooks().items():
        doc = inspect.getdoc(fn) or ""
        assert doc, name
        for param in inspect.signature(fn).parameters:
            assert f":param {param}:" in doc, f"{name} does not document {param}"
        assert "Since" in doc, name


def test_hookspec_markers_are_on_every_hook():
    for name, fn in _hooks().items():
        assert hasattr(fn, "omniact_spec"), name
