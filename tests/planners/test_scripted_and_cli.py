"""Scripted and open-loop planners, the built-in plugin registration, and the
``omniact plan`` dry run."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from omniact_sdk.actions import ResultCode
from omniact_sdk.cli import main
from omniact_sdk.planners.intent import IntentPlanner
from omniact_sdk.planners.scripted import OpenLoopPlanner, ScriptedPlanner
from omniact_sdk.plugins import PluginHost
from omniact_sdk.validation import StepValidationError

L1 = "Go to the entrance area and check whether the umbrella is still there."


def test_scripted_plays_its_calls_then_ends(registry: Any, loop: Any, make_home: Any) -> None:
    planner = ScriptedPlanner([
        {"action": "navigate_to", "parameters": {"target_location": "entrance"}},
        [{"action": "control_light", "parameters": {"device": "entrance light", "action": "on"}},
         {"action": "query_weather_api", "parameters": {"query": "rain today"}}],
    ])
    trace = loop(planner, "anything", registry, make_home())
    assert [c.action for c in trace.calls] == ["navigate_to", "control_light", "query_weather_api"]
    assert len(trace.steps) == 3 and trace.steps[-1].is_final
    planner.reset()
    assert loop(planner, "again", registry, make_home()).calls[0].action == "navigate_to"


def test_scripted_rejects_an_invalid_call(registry: Any, loop: Any, make_home: Any) -> None:
    planner = ScriptedPlanner([{"action": "navigate", "parameters": {}}])
    with pytest.raises(StepValidationError, match="unknown skill 'navigate'"):
        loop(planner, "x", registry, make_home())


def test_open_loop_replays_blind(registry: Any, loop: Any, make_home: Any) -> None:
    closed = loop(IntentPlanner(), L1, registry, make_home(failures={"navigate_to": [ResultCode.FAILED]}))
    blind = loop(OpenLoopPlanner(), L1, registry, make_home(failures={"navigate_to": [ResultCode.FAILED]}))
    # closed loop re-observes and retries; the baseline ignores the failure and reports blind
    assert [c.action for c in closed.calls] == ["navigate_to", "get_observation", "navigate_to",
                                                "get_observation", "speak"]
    assert [c.action for c in blind.calls] == ["navigate_to", "get_observation", "speak"]
    assert "no details" in blind.spoken[-1]


def test_builtin_plugin_registers_planners_and_client() -> None:
    host = PluginHost(autoload=False)
    planners = host.planners()
    assert {"intent", "llm", "scripted", "open_loop"} <= set(planners)
    assert "openai" in host.model_clients()
    assert planners["intent"](max_retries=1).max_retries == 1
    assert planners["open_loop"](inner={"name": "intent", "options": {"report": "never"}}).inner.report_policy == "never"
    client = host.model_clients()["openai"](base_url="http://127.0.0.1:9/v1", model="m")
    assert client.url == "http://127.0.0.1:9/v1/chat/completions"


def _plan(capsys: Any, *argv: str) -> tuple[int, str, str]:
    rc = main(["plan", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_plan_json_on_the_default_deployment(capsys: Any, monkeypatch: Any) -> None:
    rc, out, err = _plan(capsys, "--json", "turn on the entrance light and set the water heater to 55 degrees")
    if rc != 0 and "don't know" in err:
        pytest.skip("the installed iot_mqtt plugin's templates differ: " + err)
    assert rc == 0, err
    calls = json.loads(out)
    assert calls[0] == {"action": "control_light", "parameters": {"device": "entrance light", "action": "on"}}
    assert calls[1]["action"] == "set_home_mode" and calls[1]["parameters"]["option_text"] == "55°C"


def test_plan_text_and_question(capsys: Any) -> None:
    rc, out, err = _plan(capsys, "fly to the moon")
    assert rc == 1 and out == ""
    assert "the planner needs input" in err and "fly to the moon" in err


def test_plan_world_from_the_deployment_file(tmp_path: Path, capsys: Any) -> None:
    cfg = tmp_path / "home.toml"
    cfg.write_text('[settings.world]\ndevices = ["garage light|garage lamp"]\n'
                   '[planner]\nname = "intent"\noptions = { report = "always" }\n', encoding="utf-8")
    rc, out, err = _plan(capsys, "--json", "--config", str(cfg), "switch on the garage lamp")
    if rc != 0 and "control_light" not in out:
        assert "garage" not in err  # the device is known; only a missing light skill may stop it
        pytest.skip("no control_light skill installed")
    calls = json.loads(out)
    assert calls[0]["parameters"]["device"] == "garage light"
    assert calls[-1]["action"] == "speak"  # report = "always" from the file's planner options


def test_plan_unknown_planner_is_a_config_error(capsys: Any) -> None:
    rc, _, err = _plan(capsys, "--planner", "oracle", "x")
    assert rc == 2 and "unknown planner 'oracle'" in err and "intent" in err
