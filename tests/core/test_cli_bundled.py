"""The real CLI over the bundled plugins (as installed by scripts/setup.sh):
every entry point of every plugin distribution in plugins/ is listed and
loaded, and every skill's schema is valid, strict JSON schema."""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path

import pytest

from omniact_sdk.schema import is_strict

ROOT = Path(__file__).resolve().parents[2]


def _declared_entry_points() -> dict[str, str]:
    out = {}
    for pyproject in sorted(ROOT.glob("plugins/*/pyproject.toml")):
        project = tomllib.loads(pyproject.read_text())["project"]
        for name in project.get("entry-points", {}).get("omniact", {}):
            out[name] = project["name"]
    return out


def test_plugins_json_lists_every_bundled_entry_point(run_cli):
    proc = run_cli("plugins", "--json")
    assert proc.returncode == 0, proc.stderr
    records = {r["name"]: r for r in json.loads(proc.stdout)}
    declared = _declared_entry_points()
    assert len(declared) >= 20
    for name, dist in declared.items():
        assert name in records, f"{name} ({dist}) is not listed"
        assert records[name]["distribution"] == dist
        assert records[name]["status"] == "loaded", records[name]["error"]


def test_skills_json_is_valid_strict_schema(run_cli):
    jsonschema = pytest.importorskip("jsonschema")
    proc = run_cli("skills", "--json")
    assert proc.returncode == 0, proc.stderr
    skills = json.loads(proc.stdout)
    names = {s["name"] for s in skills}
    assert {"speak", "control_light", "web_search", "pick_and_place", "navigate_to", "store_memory"} <= names
    for s in skills:
        jsonschema.Draft202012Validator.check_schema(s["parameters"])
        assert is_strict(s["parameters"]), s["name"]
        assert s["action_type"] in ("talk", "tool", "act", "sense") and s["domain"] in ("cyber", "physical")


def test_blocking_one_entry_point_removes_just_its_skill(run_cli):
    proc = run_cli("skills", "--json", env={"OMNIACT_BLOCK_PLUGINS": "web_tools.geocode"})
    names = {s["name"] for s in json.loads(proc.stdout)}
    assert "geocode" not in names and "web_search" in names
