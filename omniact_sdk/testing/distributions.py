"""Installed-distribution stand-ins for plugin tests: real ``*.dist-info``
folders (what pip writes) with entry points, put on ``sys.path`` or
``PYTHONPATH``, so discovery runs through ``importlib.metadata`` as it does
for an installed plugin."""

from __future__ import annotations

import textwrap
from pathlib import Path

__all__ = ["write_distribution"]


def write_distribution(site: Path, dist: str, version: str, modules: dict[str, str],
                       entry_points: dict[str, str]) -> None:
    """Write a minimal installed distribution (modules + dist-info) into ``site``."""
    site.mkdir(parents=True, exist_ok=True)
    for name, source in modules.items():
        (site / f"{name}.py").write_text(textwrap.dedent(source))
    info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n")
    lines = ["[omniact]"] + [f"{k} = {v}" for k, v in entry_points.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
