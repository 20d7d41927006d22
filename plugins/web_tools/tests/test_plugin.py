"""The distribution as the SDK sees it: twelve entry points, one skill each,
strict schemas, block-listing, templates, settings errors, no I/O on import."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from omniact_sdk.actions import ActionType, Domain, ResultCode
from omniact_sdk.plugins import ENTRY_POINT_GROUP, PluginHost
from omniact_sdk.schema import is_strict
from omniact_web_tools import TOOL_NAMES

EPS = sorted((ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP) if ep.name.startswith("web_tools.")),
             key=lambda ep: ep.name)


def test_twelve_entry_points_named_after_their_tool() -> None:
    assert sorted(ep.name for ep in EPS) == sorted(f"web_tools.{t}" for t in TOOL_NAMES)
    assert len(TOOL_NAMES) == 12
    assert {ep.dist.metadata["Name"] for ep in EPS} == {"omniact-web-tools"}


@pytest.mark.parametrize("ep", EPS, ids=[ep.name for ep in EPS])
def test_each_entry_point_registers_exactly_its_tool(ep: metadata.EntryPoint) -> None:
    registry = PluginHost(only=[ep.name], builtins=False, strict=True).skills()
    assert registry.names() == [ep.name.removeprefix("web_tools.")]
    assert registry.owner(registry.names()[0]) == ep.name


def test_blocking_one_entry_point_removes_just_that_tool() -> None:
    every = set(PluginHost().skills().names())
    blocked = set(PluginHost(blocked=["web_tools.geocode"]).skills().names())
    assert every - blocked == {"geocode"}
    assert blocked - every == set()


def test_block_list_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OMNIACT_BLOCK_PLUGINS", "web_tools.news_*,web_tools.current_time")
    names = set(PluginHost(only=["web_tools.*"], builtins=False).skills().names())
    assert names == set(TOOL_NAMES) - {"news_headlines", "current_time"}


def test_schemas_are_strict_tools_in_the_cyber_domain(registry) -> None:
    assert registry.names() == sorted(TOOL_NAMES)
    for skill in registry:
        schema = skill.tool_schema()
        assert is_strict(schema["parameters"]), skill.name
        assert (schema["action_type"], schema["domain"]) == (ActionType.TOOL.value, Domain.CYBER.value)
        assert schema["description"], skill.name
        assert all(p.get("description") for p in schema["parameters"]["properties"].values()), skill.name


def test_paper_signatures(registry) -> None:
    """web_search(url, query) and query_weather_api(location, query), as in the paper's prompts."""
    def params(name: str) -> list[str]:
        return list(registry.get(name).parameters_schema()["properties"])

    assert params("web_search") == ["url", "query"]
    assert params("query_weather_api") == ["location", "query"]
    assert params("get_checklist") == ["name"]
    assert params("shopping_list") == ["action", "item"]
    assert params("send_notification") == ["message", "topic"]


def test_omniact_skills_json_lists_all_twelve_strict() -> None:
    cli = Path(sys.executable).with_name("omniact")
    if not cli.exists():
        pytest.skip("the omniact command is not installed in this environment")
    out = subprocess.run([str(cli), "skills", "--json"], capture_output=True, text=True, timeout=60, check=True)
    listed = {s["name"]: s for s in json.loads(out.stdout)}
    for name in TOOL_NAMES:
        assert listed[name]["plugin"] == f"web_tools.{name}"
        assert is_strict(listed[name]["parameters"])


_SLOT = re.compile(r"\{(\w+)(?::(\w+))?\}")
_FIXED = re.compile(r"\|(?=\s*\w+\s*=)")  # the top-level "|key=value" part


def test_sentences_fill_only_real_parameters(registry) -> None:
    for skill in registry:
        fields = set(skill.Params.model_fields)
        assert len(skill.sentences) >= 2, skill.name
        for template in skill.sentences:
            text, *rest = _FIXED.split(template, maxsplit=1)
            fixed = rest[0] if rest else ""
            slots = {m.group(2) or m.group(1) for m in _SLOT.finditer(text)}
            keys = {pair.split("=")[0].strip() for pair in fixed.split(",") if pair.strip()}
            assert slots | keys <= fields, (skill.name, template)


def test_intent_matcher_understands_the_papers_l3_requests(registry) -> None:
    pytest.importorskip("hassil")
    from omniact_sdk.planners.intent.matcher import IntentMatcher

    matcher = IntentMatcher(registry, {})
    assert matcher.problems == []
    rain = matcher.match("Check whether it is going to rain today")
    assert rain is not None and rain.skill.name == "query_weather_api" and rain.slots.get("query") == "rain today"
    dishes = matcher.match("Check the simple steps for organizing the dishes")
    assert dishes is not None and dishes.skill.name == "get_checklist"
    assert dishes.slots["name"].strip() == "organizing the dishes"
    milk = matcher.match("add oat milk to the shopping list")
    assert milk is not None and (milk.skill.name, milk.slots) == ("shopping_list", {"item": "oat milk", "action": "add"})


def test_import_does_no_io() -> None:
    """Importing every tool module and building the skills opens no file and no socket."""
    code = """
import omniact_sdk.skills, omniact_sdk.config, omniact_sdk.plugins  # the core (and pydantic's plugin scan) first
import builtins, io, socket, sys
def refuse(*a, **k):
    raise AssertionError(f"I/O at import: {a[:1]}")
builtins.open = io.open = refuse
socket.socket.connect = refuse
socket.getaddrinfo = refuse
import importlib
for name in %r:
    module = importlib.import_module("omniact_web_tools.tools." + name)
    got = []
    module.omniact_register_skills(register=got.append)
    assert len(got) == 1 and got[0].name == name, got
print("ok")
""" % (list(TOOL_NAMES),)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


# -- settings errors are results that say what to fix ----------------------------

@pytest.mark.parametrize("table, words", [
    ({"web_serch": {"provider": "http"}}, ["web_serch", "not a web tool"]),
    ({"web_search": {"provider": "bing"}}, ["unknown provider", "searxng"]),
    ({"web_search": {"provider": "http"}}, ["base_url is not set"]),
    ({"web_search": {"provider": "http", "base_url": "file:///etc/passwd"}}, ["base_url", "http and https"]),
    ({"web_search": {"provider": "http", "base_url": "http://127.0.0.1:9", "api_key_env": "NO_SUCH_VAR_42"}},
     ["NO_SUCH_VAR_42", "not set"]),
    ({"web_search": {"timeout": 3}}, ["settings.web_tools.web_search.timeout", "unknown key"]),
    ({"retries": 99}, ["settings.web_tools.retries"]),
])
def test_configuration_errors(table, words, call) -> None:
    r = call("web_search", {"url": None, "query": "x"}, table)
    assert (r.code, r.data["reason"]) == (ResultCode.UNAVAILABLE, "config"), r.message
    for w in words:
        assert w in r.message


def test_inline_secret_is_never_shown(call) -> None:
    from omniact_web_tools.settings import ToolSettings

    s = ToolSettings(api_key="hunter2-secret")
    assert "hunter2" not in repr(s) and "hunter2" not in s.model_dump_json()
    r = call("home_state", {"entity_id": "light.x"},
             {"home_state": {"provider": "http", "base_url": "http://127.0.0.1:9", "api_key": "hunter2-secret",
                             "retries": 0}})
    assert r.code is ResultCode.UNAVAILABLE and "hunter2" not in r.model_dump_json()


def test_docs_cover_every_tool_its_signature_and_settings(registry) -> None:
    """docs/web_tools.md cannot drift: each tool's heading shows its real
    parameters and its section names every tool-specific setting."""
    from omniact_web_tools.settings import ToolSettings

    doc = (Path(__file__).resolve().parents[3] / "docs" / "web_tools.md").read_text(encoding="utf-8")
    sections = re.split(r"^### ", doc, flags=re.M)
    for skill in registry:
        params = ", ".join(skill.Params.model_fields)
        section = next((s for s in sections if re.match(rf"\d+\. `{skill.name}\({re.escape(params)}\)`", s)), None)
        assert section is not None, f"docs/web_tools.md lacks a '### N. `{skill.name}({params})`' section"
        own = set(skill.Settings.model_fields) - set(ToolSettings.model_fields)
        for key in own:
            assert f"`{key}" in section, f"docs/web_tools.md: {skill.name} does not document setting {key!r}"
