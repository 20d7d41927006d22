"""Dependency flows one way: no module of the core imports a plugin package,
not even lazily inside a function or under TYPE_CHECKING. Plugins are found at
run time through hooks; a core module that names one breaks every deployment
without it (another simulator, a real robot)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CORE = ROOT / "omniact_sdk"


def _plugin_packages() -> set[str]:
    """The import names of every bundled distribution under plugins/ (and the worked example)."""
    names = set()
    for folder in [*(ROOT / "plugins").iterdir(), *(ROOT / "examples").iterdir()]:
        for pkg in folder.glob("*/__init__.py") if folder.is_dir() else ():
            names.add(pkg.parent.name)
    return names


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module))
    return out


def test_the_plugin_packages_are_found():
    assert {"omniact_sim_mujoco", "omniact_iot_mqtt", "omniact_web_tools", "omniact_bench"} <= _plugin_packages()


def test_no_core_module_imports_a_plugin():
    plugins = _plugin_packages()
    offences = [f"{path.relative_to(ROOT)}:{line}: imports {name}"
                for path in sorted(CORE.rglob("*.py"))
                for line, name in _imports(path) if name.split(".")[0] in plugins]
    assert not offences, "the core must not import plugins:\n" + "\n".join(offences)


@pytest.mark.parametrize("source", ["import omniact_sim_mujoco.world", "from omniact_iot_mqtt import x",
                                    "def f():\n    from omniact_bench.tasks import runner"])
def test_the_scan_sees_every_kind_of_import(source, tmp_path):
    path = tmp_path / "m.py"
    path.write_text(source)
    assert any(name.split(".")[0] in _plugin_packages() for _, name in _imports(path))


def _own_package(test_file: Path) -> str:
    """The package a test folder tests: the core for tests/, a plugin's for plugins/NAME/tests/."""
    rel = test_file.relative_to(ROOT).parts
    if rel[0] in ("plugins", "examples") and len(rel) > 2:
        pkgs = [p.parent.name for p in (ROOT / rel[0] / rel[1]).glob("*/__init__.py")]
        return pkgs[0] if pkgs else ""
    return "omniact_sdk"


def test_tests_import_nothing_private_from_another_package():
    """A test may reach into its own package's private names, never into another's."""
    offences = []
    folders = [ROOT / "tests", *(ROOT / "plugins").glob("*/tests"), *(ROOT / "examples").glob("*/tests")]
    for path in sorted(p for folder in folders for p in folder.rglob("*.py")):
        own = _own_package(path)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                parts = node.module.split(".")
                if parts[0] == own or not parts[0].startswith("omniact"):
                    continue
                names = [a.name for a in node.names]
                if any(p.startswith("_") for p in parts) or any(n.startswith("_") for n in names):
                    offences.append(f"{path.relative_to(ROOT)}:{node.lineno}: from {node.module} import {', '.join(names)}")
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    parts = alias.name.split(".")
                    if parts[0] != own and parts[0].startswith("omniact") and any(p.startswith("_") for p in parts):
                        offences.append(f"{path.relative_to(ROOT)}:{node.lineno}: import {alias.name}")
    assert not offences, "private imports across packages:\n" + "\n".join(offences)
