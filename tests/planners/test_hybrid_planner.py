"""The hybrid planner (intent first, the LLM planner for what it asks about)
against the canned model server, a real HTTP server process on loopback."""

from __future__ import annotations

import json
import socket
from typing import Any

from omniact_sdk.models import OpenAIChatClient
from omniact_sdk.planners import Planner
from omniact_sdk.planners.dry_run import dry_run
from omniact_sdk.planners.hybrid import HybridPlanner, make_hybrid_planner
from omniact_sdk.planners.intent import IntentPlanner
from omniact_sdk.planners.llm import LLMPlanner
from omniact_sdk.plugins import PluginHost

UNDERSTOOD = "Turn on the entrance light."
NOT_UNDERSTOOD = "It is too dark by the front door, do something"


def _answer(next_step: Any, **kw: Any) -> dict[str, Any]:
    return {"content": json.dumps({
        "current_step_analysis": {"visual_state": "", "task_progress": "", "next_action_reasoning": "dark entrance"},
        "next_step": next_step, "needs_human_input": False, "user_question": None, **kw})}


LIGHT_ON = {"step_number": 1, "agent": "", "location": "", "action": "control_light", "action_type": "tool",
            "parameters": {"device": "entrance light", "action": "on"}}


def _hybrid(server: Any, **fallback: Any) -> HybridPlanner:
    client = OpenAIChatClient(server.url, model="canned", timeout=5.0, max_retries=0,
                              response_format="json_object_schema")
    return HybridPlanner(IntentPlanner(understanding="templates"), LLMPlanner(client, **fallback))


def test_is_a_planner_and_registered(server: Any) -> None:
    planner = PluginHost(autoload=False).planners()["hybrid"](
        local={"understanding": "templates", "report": "never"},
        fallback={"base_url": server.url, "model": "canned", "response_format": "json_object_schema",
                  "max_repairs": 1})
    assert isinstance(planner, Planner) and planner.name == "hybrid"
    assert planner.local.report_policy == "never" and planner.fallback.max_repairs == 1
    assert planner.fallback.client.url == server.url + "/v1/chat/completions"


def test_understood_request_never_reaches_the_model(server: Any, registry: Any, world: Any,
                                                    loop: Any, make_home: Any) -> None:
    server.script(default=_answer(None))
    planner = _hybrid(server)
    result = dry_run(planner, UNDERSTOOD, registry, world=world)
    assert result.question is None
    assert result.as_json() == [{"action": "control_light",
                                 "parameters": {"device": "entrance light", "action": "on"}}]
    trace = loop(planner, "Pick up the pillbox from the tray and put it into the basket.", registry, make_home())
    assert [c.action for c in trace.calls] == ["pick_and_place"] and trace.question is None
    assert planner.route == "local" and planner.handoffs == 0
    assert server.requests() == []


def test_request_the_intent_planner_asks_about_goes_to_the_model(server: Any, registry: Any, world: Any) -> None:
    local_alone = IntentPlanner(understanding="templates")
    assert dry_run(local_alone, NOT_UNDERSTOOD, registry, world=world).question  # the local planner would ask
    server.script(_answer(LIGHT_ON), _answer(None))
    planner = _hybrid(server)
    result = dry_run(planner, NOT_UNDERSTOOD, registry, world=world)
    assert result.question is None
    assert result.as_json() == [{"action": "control_light",
                                 "parameters": {"device": "entrance light", "action": "on"}}]
    assert planner.route == "fallback" and planner.handoffs == 1
    requests = server.requests()
    assert len(requests) == 2  # one per step, the whole request went to the model
    user = requests[0]["body"]["messages"][1]["content"]
    assert f"User request: {NOT_UNDERSTOOD}" in user
    assert "control_light" in json.dumps(requests[0]["body"]["response_format"]["schema"])
    # the next request is a new one: local first again
    server.script(default=_answer(None))
    assert dry_run(planner, UNDERSTOOD, registry, world=world).calls[0].action == "control_light"
    assert planner.route == "local" and server.requests() == []


def test_invalid_model_output_ends_in_a_question(server: Any, registry: Any, world: Any, loop: Any,
                                                 make_home: Any) -> None:
    server.script(default={"content": "I would turn on a light, probably."})
    planner = _hybrid(server, max_repairs=1)
    result = dry_run(planner, NOT_UNDERSTOOD, registry, world=world)
    assert result.calls == []
    assert result.question is not None and "I did not understand" in result.question  # the local question
    assert planner.route == "fallback_failed" and "no valid step in 2 attempts" in str(planner.fallback_error)
    assert len(server.requests()) == 2
    # the user's answer goes to the planner that asked: the local one
    trace = loop(planner, NOT_UNDERSTOOD, registry, make_home(), extra={"user_reply": "turn on the entrance light"})
    assert [c.action for c in trace.calls] == ["control_light"] and trace.question is None
    assert planner.route == "local"


def test_model_asking_is_passed_through(server: Any, registry: Any, world: Any) -> None:
    server.script(_answer(None, needs_human_input=True, user_question="Which light should I turn on?"))
    result = dry_run(_hybrid(server), NOT_UNDERSTOOD, registry, world=world)
    assert result.question == "Which light should I turn on?" and result.calls == []


def test_unreachable_model_ends_in_a_question(registry: Any, world: Any) -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    planner = make_hybrid_planner(local={"understanding": "templates"},
                                  fallback={"base_url": f"http://127.0.0.1:{port}", "max_retries": 0,
                                            "timeout": 2})
    result = dry_run(planner, NOT_UNDERSTOOD, registry, world=world)
    assert result.question is not None and result.calls == []
    assert planner.route == "fallback_failed" and "cannot reach" in str(planner.fallback_error)
