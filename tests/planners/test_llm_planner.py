"""The LLM planner against a real OpenAI-compatible server process on loopback
answering canned completions: valid step, invalid -> repaired, invalid forever
-> clear error, timeout."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from omniact_sdk.actions import CallOutcome, SkillCall, SkillResult, StepFeedback
from omniact_sdk.hal.camera import Frame
from omniact_sdk.models import ModelTimeoutError, OpenAIChatClient
from omniact_sdk.planners.base import PlanningContext
from omniact_sdk.planners.errors import PlannerError
from omniact_sdk.planners.llm import LLMPlanner, extract_json, make_llm_planner
from omniact_sdk.testing.paper_world import paper_world

GOOD = {
    "current_step_analysis": {"visual_state": "tray with pillbox", "task_progress": "nothing done",
                              "next_action_reasoning": "move it"},
    "next_step": {"step_number": 7, "agent": "ur5e_arm", "location": "home", "action": "pick_and_place",
                  "action_type": "act", "parameters": {"item_name": "pillbox", "source": "tray", "target": "basket"}},
    "needs_human_input": False,
    "user_question": None,
}


def _planner(server: Any, **kw: Any) -> LLMPlanner:
    client = OpenAIChatClient(server.url, model="canned", timeout=kw.pop("timeout", 5.0), backoff=0.01,
                              max_retries=kw.pop("max_retries", 0), response_format="json_object_schema")
    return LLMPlanner(client, **kw)


def _ctx(registry: Any, **kw: Any) -> PlanningContext:
    return PlanningContext(request="Pick up the pillbox from the tray and put it into the basket.",
                           registry=registry, world=paper_world(), **kw)


def test_valid_step(server: Any, registry: Any) -> None:
    server.script({"content": json.dumps(GOOD)})
    planner = _planner(server)
    step = planner.next_step(_ctx(registry, step_number=3))
    [call] = step.calls
    assert call.action == "pick_and_place" and call.parameters["item_name"] == "pillbox"
    assert call.step_number == 3  # the loop's count, not the model's
    [req] = server.requests()
    body = req["body"]
    system, user = body["messages"][0]["content"], body["messages"][1]["content"]
    # the paper's prompt structure, built from the registry
    for part in ("Operating loop:", "Allowed actions:", "Visual feedback rules:", "Return exactly one JSON object"):
        assert part in system
    assert "- pick_and_place(item_name, source, target) [act]" in system
    assert "- get_observation(target) [sense]" in system
    assert "User request: Pick up the pillbox" in user and "Known names:" in user
    schema = body["response_format"]["schema"]
    variants = schema["properties"]["next_step"]["anyOf"][0]["anyOf"]  # one per skill, with its parameters
    pick = next(v for v in variants if v["properties"]["action"] == {"const": "pick_and_place"})
    assert pick["properties"]["action_type"] == {"const": "act"}
    assert set(pick["properties"]["parameters"]["properties"]) == {"item_name", "source", "target"}
    assert len(variants) == len(registry)


def test_answer_schema_accepts_valid_answers_and_rejects_invented_ones(registry: Any) -> None:
    import jsonschema

    from omniact_sdk.planners import prompts
    from omniact_sdk.plugins import PluginHost

    schema = prompts.step_schema(registry)
    jsonschema.validate(GOOD, schema)
    jsonschema.validate(dict(GOOD, next_step=None, needs_human_input=True, user_question="Which basket?"), schema)
    light = {"step_number": 1, "agent": "", "location": "", "action": "control_light", "action_type": "tool",
             "parameters": {"device": "entrance light", "action": "on", "brightness": None}}
    jsonschema.validate(dict(GOOD, next_step=[light, GOOD["next_step"]]), schema)
    for bad in (dict(GOOD["next_step"], action="fly"), dict(GOOD["next_step"], action_type="tool"),
                dict(GOOD["next_step"], parameters={"item": "pillbox", "source": "tray", "target": "basket"})):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(dict(GOOD, next_step=bad), schema)
    # every skill of the full deployment: refs inlined (the schema nests), no private keys, no length bounds
    text = json.dumps(prompts.step_schema(PluginHost().skills()))
    assert "$ref" not in text and "vocabulary" not in text and "maxLength" not in text


def test_invalid_answer_is_sent_back_and_repaired(server: Any, registry: Any) -> None:
    bad = dict(GOOD, next_step=dict(GOOD["next_step"], action="pick_place",
                                    parameters={"item": "pillbox", "source": "tray", "target": "basket"}))
    server.script({"content": "Sure! Here is the plan: " + json.dumps(bad)}, {"content": json.dumps(GOOD)})
    planner = _planner(server, max_repairs=2)
    step = planner.next_step(_ctx(registry))
    assert step.calls[0].action == "pick_and_place"
    assert planner.attempts == 2
    second = server.requests()[1]["body"]["messages"]
    assert second[-2]["role"] == "assistant" and "pick_place" in second[-2]["content"]
    feedback = second[-1]["content"]
    assert "The step was not executed because it is invalid" in feedback
    assert "unknown skill 'pick_place'" in feedback and "pick_and_place" in feedback


def test_not_json_then_wrong_parameter_then_valid(server: Any, registry: Any) -> None:
    wrong = dict(GOOD, next_step=dict(GOOD["next_step"], parameters={"item_name": "pillbox", "source": "tray"}))
    server.script({"content": "I think we should move the pillbox."}, {"content": json.dumps(wrong)},
                  {"content": "```json\n" + json.dumps(GOOD) + "\n```"})
    planner = _planner(server, max_repairs=2)
    assert planner.next_step(_ctx(registry)).calls[0].parameters["target"] == "basket"
    texts = [r["body"]["messages"][-1]["content"] for r in server.requests()[1:]]
    assert "not a JSON object" in texts[0]
    assert "next_step.parameters.target: required parameter is missing" in texts[1]


def test_answer_cut_off_at_the_token_limit_is_named(server: Any, registry: Any) -> None:
    server.script({"content": json.dumps(GOOD)[:90], "finish_reason": "length"}, {"content": json.dumps(GOOD)})
    planner = _planner(server, max_repairs=1)
    assert planner.next_step(_ctx(registry)).calls[0].action == "pick_and_place"
    feedback = server.requests()[1]["body"]["messages"][-1]["content"]
    assert "cut off at the token limit (max_tokens)" in feedback and "not a JSON object" in feedback


def test_invalid_forever_is_a_clear_error(server: Any, registry: Any) -> None:
    server.script(default={"content": json.dumps(dict(GOOD, next_step=dict(GOOD["next_step"], action="fly")))})
    planner = _planner(server, max_repairs=2)
    with pytest.raises(PlannerError, match=r"no valid step in 3 attempts; last problems: .*unknown skill 'fly'"):
        planner.next_step(_ctx(registry))
    assert len(server.requests()) == 3


def test_timeout_is_reported(server: Any, registry: Any) -> None:
    server.script(default={"content": json.dumps(GOOD), "delay": 1.0})
    planner = _planner(server, timeout=0.3, max_retries=1)
    with pytest.raises(ModelTimeoutError, match="no answer from .* within 0.3 s"):
        planner.next_step(_ctx(registry))


def test_null_ends_the_task_and_questions_surface(server: Any, registry: Any) -> None:
    done = dict(GOOD, next_step=None)
    ask = {k: v for k, v in GOOD.items() if k != "user_question"}  # the paper's navigation prompt's spelling
    ask.update(next_step=None, needs_human_input=True, human_question="Which basket?")
    server.script({"content": json.dumps(done)}, {"content": json.dumps(ask)})
    planner = _planner(server)
    assert planner.next_step(_ctx(registry)).is_final
    step = planner.next_step(_ctx(registry))
    assert step.needs_human_input and step.user_question == "Which basket?"


def test_parallel_calls_in_one_step(server: Any, registry: Any) -> None:
    calls = [{"step_number": 1, "agent": "", "location": "", "action": "control_light", "action_type": "tool",
              "parameters": {"device": "entrance light", "action": "on"}},
             {"step_number": 1, "agent": "", "location": "", "action": "query_weather_api", "action_type": "tool",
              "parameters": {"query": "rain today"}}]
    server.script({"content": json.dumps(dict(GOOD, next_step=calls))})
    step = _planner(server).next_step(_ctx(registry))
    assert [c.action for c in step.calls] == ["control_light", "query_weather_api"]


def test_feedback_memory_and_image_reach_the_model(server: Any, registry: Any) -> None:
    server.script({"content": json.dumps(GOOD)})
    call = SkillCall(action="pick_and_place", parameters={"item_name": "pillbox", "source": "tray", "target": "basket"})
    history = [StepFeedback(step_number=1, outcomes=[CallOutcome(
        call=call, result=SkillResult.failure(code="PREEMPTED", message="monitor: object dropped"),  # type: ignore[arg-type]
        state_update="the pillbox is on the table, not in the basket")])]
    frame = Frame(image=np.full((4, 4, 3), 128, dtype=np.uint8), timestamp=0.0, camera="wrist")
    ctx = _ctx(registry, history=history, observation=frame, memory_context="User prefers the blue basket.",
               step_number=2)
    _planner(server).next_step(ctx)
    content = server.requests()[0]["body"]["messages"][1]["content"]
    text = content[0]["text"]
    assert 'PREEMPTED: "monitor: object dropped"' in text
    assert 'visual delta: "the pillbox is on the table, not in the basket"' in text
    assert "User prefers the blue basket." in text
    assert content[1]["image_url"]["url"].startswith("data:image/png;base64,")


def test_usage_and_model_time_are_recorded(server: Any, registry: Any) -> None:
    server.script({"content": json.dumps(GOOD), "usage": {"prompt_tokens": 900, "completion_tokens": 60,
                                                          "total_tokens": 960}})
    planner = _planner(server)
    planner.next_step(_ctx(registry))
    assert planner.client.usage.total_tokens == 960  # type: ignore[attr-defined]
    assert planner.model_seconds > 0


def test_factory_splits_client_and_planner_options(server: Any) -> None:
    planner = make_llm_planner(base_url=server.url, model="m", timeout=3, max_repairs=4,
                               response_format="json_object_schema")
    assert planner.max_repairs == 4
    assert isinstance(planner.client, OpenAIChatClient) and planner.client.timeout == 3
    with pytest.raises(PlannerError, match="bad option"):
        make_llm_planner(base_urll="x")


def test_extract_json_tolerates_prose_and_fences() -> None:
    assert extract_json('noise {"a": 1} trailing') == {"a": 1}
    assert extract_json('```json\n{"a": 2}\n```') == {"a": 2}
    # llama-cpp-python's grammar lets a raw newline into a string (SmolLM2 wrote one)
    assert extract_json('{"a": "line one\nline two\ttab"}') == {"a": "line one\nline two\ttab"}


def test_raw_newline_in_a_constrained_answer_is_accepted(server: Any, registry: Any) -> None:
    text = json.dumps(GOOD).replace('"nothing done"', '"nothing\ndone"')
    assert "nothing\ndone" in text  # a raw newline, as llama.cpp's server sends it
    server.script({"content": text})
    planner = _planner(server, max_repairs=0)
    assert planner.next_step(_ctx(registry)).calls[0].action == "pick_and_place"
