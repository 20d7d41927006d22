"""The evaluator on hand-made states: no simulator, no broker."""

from __future__ import annotations

from typing import Any

import pytest

from omniact_sdk.actions import CallOutcome, ResultCode, SkillCall, SkillResult
from omniact_bench.tasks import CallRecord, Task, evaluate


def _task(subtasks: list[dict[str, Any]], success: list[dict[str, Any]] = (), **kw: Any) -> Task:
    return Task.model_validate({"id": "t", "platform": "navigation", "level": "L3", "request": "r",
                                "subtasks": subtasks, "success": list(success), "runs": [{"seed": 0}], **kw})


def _oracle(**objects: str) -> dict[str, Any]:
    kinds = {"bowl_1": "bowl", "bowl_2": "bowl"}
    return {"scene": "tabletop", "sim_time": 1.0,
            "objects": {n: {"kind": kinds.get(n, n), "position": (0, 0, 0), "location": loc, "held": False}
                        for n, loc in objects.items()},
            "gripper": {"width": 0.08, "holding": None},
            "base": {"x": 1.3, "y": 1.1, "theta": 3.1, "room": "entrance", "place": "entrance", "status": "arrived"}}


def _call(step: int, skill: str, code: str = "OK", data: Any = None, **params: Any) -> CallRecord:
    return CallRecord(step=step, skill=skill, params=params, code=code, data=data or {})


def test_object_placement_and_classes() -> None:
    t = _task([{"name": "bowls in basket", "check": [{"type": "object_at", "object": "bowl", "at": "basket"}]},
               {"name": "pillbox kept out of the basket",
                "check": [{"type": "object_at", "object": "pillbox", "at": ["basket"], "negate": True}]}],
              success=[{"type": "gripper_empty"}])
    ok = evaluate(t, None, _oracle(bowl_1="basket", bowl_2="basket", pillbox="tray"))
    assert ok.e2e and ok.sub == 1.0
    half = evaluate(t, None, _oracle(bowl_1="basket", bowl_2="table", pillbox="tray"))
    assert not half.e2e and half.sub == 0.5
    assert "bowl_2 in table" in half.details[0]
    held = _oracle(bowl_1="basket", bowl_2="basket", pillbox="tray")
    held["gripper"]["holding"] = "pillbox"
    s = evaluate(t, None, held)
    assert s.sub == 1.0 and not s.e2e and "still holds pillbox" in s.details[0]


def test_unknown_object_fails_with_a_reason() -> None:
    t = _task([{"name": "x", "check": [{"type": "object_at", "object": "teapot", "at": "tray"}]}])
    s = evaluate(t, None, _oracle(cup="tray"))
    assert not s.e2e and "no object 'teapot'" in s.details[0]


def test_base_at_end_and_at_some_point() -> None:
    t = _task([{"name": "kitchen visited", "check": [{"type": "base_at", "place": "kitchen", "ever": True}]}],
              success=[{"type": "base_at", "place": "entrance"}])
    o = _oracle(cup="kitchen_counter")
    kitchen = {**o, "base": {**o["base"], "place": "kitchen"}}
    assert evaluate(t, None, o, oracle_history=[kitchen]).e2e
    s = evaluate(t, None, o)
    assert not s.e2e and s.sub == 0.0


def test_device_state_ops_and_names() -> None:
    devices = {"Entrance Light": {"kind": "light", "state": "on", "brightness": 80},
               "Water Heater": {"kind": "select", "option": "55°C"},
               "Air Conditioner": {"kind": "climate", "power": "on", "mode": "cool", "temperature": 24.0}}

    def check(**p: Any) -> bool:
        t = _task([{"name": "d", "check": [{"type": "device", **p}]}])
        return evaluate(t, None, None, devices).e2e

    assert check(device="entrance light", attribute="state", value="ON")
    assert check(device="entrance-light", attribute="brightness", op="ge", value=80)
    assert not check(device="entrance light", attribute="brightness", op="gt", value=80)
    assert check(device="water heater", attribute="option", value="55°C")
    assert check(device="heater", attribute="option", op="in", value=["50°C", "55°C"])
    assert check(device="air conditioner", attribute="temperature", value=24)
    assert not check(device="air conditioner", attribute="mode", op="ne", value="cool")
    assert not check(device="garage door", attribute="state", value="on")
    with pytest.raises(ValueError, match="op 'in' takes a list"):
        _task([{"name": "d", "check": [{"type": "device", "device": "x", "attribute": "y", "op": "in", "value": 1}]}])


def test_calls_match_params_data_code_and_aliases() -> None:
    t = _task([{"name": "weather", "check": [{"type": "call", "skill": "query_weather_api", "params": {"query": "rain"}}]},
               {"name": "ac", "check": [{"type": "call", "skill": "control_air_conditioner",
                                          "params": {"temperature": 24, "action": ["on", "set"]}}]},
               {"name": "at entrance", "check": [{"type": "call", "skill": "navigate_to",
                                                   "params": {"target_location": "entrance"},
                                                   "data": {"location": "entrance"}}]}])
    calls = [_call(1, "query_weather_api", query="rain today"), _call(2, "control_AC", temperature="24", action="on"),
             _call(3, "navigate_to", "FAILED", {"location": "living_room"}, target_location="entrance"),
             _call(5, "navigate_to", data={"location": "entrance"}, target_location="entrance")]
    s = evaluate(t, None, None, None, calls)
    assert s.e2e, s.details
    assert [c.step for st in s.subtasks for c in st.checks] == [1, 2, 5]
    failed = evaluate(t, None, None, None, calls[:3])
    assert failed.sub == pytest.approx(2 / 3) and "step 3: FAILED" in failed.details[0]


def test_order_of_sub_tasks_is_enforced() -> None:
    subtasks = [{"name": "light", "check": [{"type": "call", "skill": "control_light"}]},
                {"name": "go", "check": [{"type": "call", "skill": "navigate_to"}]}]
    calls = [_call(1, "navigate_to", target_location="entrance"), _call(2, "control_light", device="entrance")]
    s = evaluate(_task(subtasks), None, None, None, calls)
    assert not s.e2e and "out of order" in s.details[0]
    assert evaluate(_task(subtasks, ordered=False), None, None, None, calls).e2e


def test_min_count() -> None:
    t = _task([{"name": "two picks", "check": [{"type": "call", "skill": "pick_and_place", "min_count": 2}]}])
    assert not evaluate(t, None, None, None, [_call(1, "pick_and_place")]).e2e
    assert evaluate(t, None, None, None, [_call(1, "pick_and_place"), _call(3, "pick_and_place")]).e2e


PRESENCE = [{"name": "report", "check": [{"type": "spoken_presence", "object": "umbrella", "at": ["umbrella_stand"]}]}]


@pytest.mark.parametrize("location, said, ok", [
    ("umbrella_stand", "The umbrella is at the entrance.", True),
    ("umbrella_stand", "The umbrella is not at the entrance.", False),
    ("removed", "The umbrella is not at the entrance.", True),
    ("removed", "Yes, the umbrella is still there.", False),
    ("removed", "I could not find the umbrella.", True),
    ("umbrella_stand", "It will rain. Done: go to the entrance.", False),  # says nothing about it
    ("umbrella_stand", "The umbrella is here. The umbrella is missing.", False),  # contradicts itself
    ("umbrella_stand", "Umbrellas: one, by the door.", True),
])
def test_spoken_presence_is_checked_against_the_world(location: str, said: str, ok: bool) -> None:
    s = evaluate(_task(PRESENCE), None, _oracle(umbrella=location), spoken=said)
    assert s.e2e is ok, s.details


def test_spoken_presence_of_a_class_means_every_instance() -> None:
    t = _task([{"name": "r", "check": [{"type": "spoken_presence", "object": "bowl", "at": ["basket"]}]}])
    said = "Done: the bowls are in the basket."
    assert evaluate(t, None, _oracle(bowl_1="basket", bowl_2="basket"), spoken=said).e2e
    assert not evaluate(t, None, _oracle(bowl_1="basket", bowl_2="table"), spoken=said).e2e


def test_spoken_facts_come_from_the_tool_result() -> None:
    rain = [{"name": "r", "check": [{"type": "spoken_fact", "skill": "query_weather_api", "field": "will_rain",
                                     "topic": ["rain", "snow"]}]}]
    wet = [_call(1, "query_weather_api", data={"will_rain": True, "summary": "snow"})]
    dry = [_call(1, "query_weather_api", data={"will_rain": False, "summary": "partly cloudy"})]
    assert evaluate(_task(rain), None, None, None, wet, "Yes, snow is likely in Berlin today.").e2e
    assert not evaluate(_task(rain), None, None, None, dry, "Yes, snow is likely in Berlin today.").e2e
    assert evaluate(_task(rain), None, None, None, dry, "No, rain is unlikely in Tokyo today.").e2e
    s = evaluate(_task(rain), None, None, None, [], "It will rain.")
    assert not s.e2e and "no OK query_weather_api call" in s.details[0]
    summary = [{"name": "r", "check": [{"type": "spoken_fact", "skill": "query_weather_api", "field": "summary"}]}]
    assert evaluate(_task(summary), None, None, None, dry, "From the weather service: partly cloudy.").e2e
    assert not evaluate(_task(summary), None, None, None, dry, "It is sunny.").e2e


def test_spoken_fact_paths_and_long_values() -> None:
    t = _task([{"name": "r", "check": [{"type": "spoken_fact", "skill": "get_checklist", "field": "items.0.text"}]}])
    calls = [_call(1, "get_checklist", data={"items": [{"text": "Check the weather and take an umbrella if it will rain"}]})]
    assert evaluate(t, None, None, None, calls, "From the checklist: check the weather and take an umbrella if...").e2e
    assert not evaluate(t, None, None, None, calls, "From the checklist: turn off the lights.").e2e
    t2 = _task([{"name": "r", "check": [{"type": "spoken_fact", "skill": "geocode", "field": "places.0.latitude"}]}])
    geo = [_call(1, "geocode", data={"places": [{"latitude": 52.52}]})]
    assert evaluate(t2, None, None, None, geo, "Berlin, Germany: 52.52000, 13.40500").e2e
    assert not evaluate(t2, None, None, None, [_call(1, "geocode", data={"places": []})], "52.52").e2e


def test_spoken_mentions() -> None:
    t = _task([{"name": "r", "check": [{"type": "spoken_mentions", "all": ["kitchen"], "any": ["cup", "mug"]}]}])
    assert evaluate(t, None, spoken="The mug is in the kitchen.").e2e
    assert not evaluate(t, None, spoken="The cup is here.").e2e
    assert not evaluate(t, None, spoken=[]).e2e


def test_calls_and_speech_are_read_from_the_run_record() -> None:
    """run.json plus steps.jsonl records (CallOutcome dumps) are enough."""
    def outcome(action: str, code: ResultCode = ResultCode.OK, **params: Any) -> dict[str, Any]:
        return CallOutcome(call=SkillCall(action=action, parameters=params),
                           result=SkillResult(code=code, data={"location": "entrance"})).model_dump(mode="json")

    steps = [{"step_number": 1, "outcomes": [outcome("navigate_to", target_location="entrance")]},
             {"step_number": 2, "outcomes": [outcome("get_observation", target="umbrella")]},
             {"step_number": 3, "outcomes": [outcome("speak", message="The umbrella is at the entrance.")]}]
    t = _task([{"name": "go", "check": [{"type": "call", "skill": "navigate_to", "data": {"location": "entrance"}}]},
               {"name": "look", "check": [{"type": "call", "skill": "get_observation", "params": {"target": "umbrella"}}]},
               *PRESENCE])
    run = {"request": "r", "outcome": "done", "final_report": None, "steps": steps}
    s = evaluate(t, run, _oracle(umbrella="umbrella_stand"))
    assert s.e2e and s.outcome == "done", s.details
    # The final report counts as spoken when no speak call carried it.
    run2 = {"final_report": "The umbrella is not at the entrance.", "steps": steps[:2]}
    assert not evaluate(t, run2, _oracle(umbrella="umbrella_stand")).e2e
    assert evaluate(t, run2, _oracle(umbrella="removed")).e2e


def test_score_is_json() -> None:
    t = _task(PRESENCE)
    data = evaluate(t, None, _oracle(umbrella="removed"), spoken="gone").model_dump(mode="json")
    assert data["task_id"] == "t" and data["e2e"] is False and data["subtasks"][0]["checks"][0]["type"] == "spoken_presence"


def test_a_run_folder_scores_through_load_run(tmp_path: Any) -> None:
    import json

    from omniact_bench.tasks import load_run

    steps = [{"step_number": 1, "outcomes": [
        CallOutcome(call=SkillCall(action="speak", parameters={"message": "The umbrella is not at the entrance."}),
                    result=SkillResult(code=ResultCode.OK)).model_dump(mode="json")]}]
    (tmp_path / "run.json").write_text(json.dumps({"request": "r", "outcome": "done", "final_report": None}))
    (tmp_path / "steps.jsonl").write_text("\n".join(json.dumps(s) for s in steps) + "\n{torn")
    run = load_run(tmp_path)
    assert run["outcome"] == "done" and len(run["steps"]) == 1
    assert evaluate(_task(PRESENCE), run, _oracle(umbrella="removed")).e2e


def test_a_checklist_read_aloud_is_not_a_presence_claim():
    from omniact_bench.tasks.evaluate import _claims

    said = ["Leaving the house: lock the door; take an umbrella if rain is forecast. The umbrella is not at the entrance."]
    assert _claims(said, ["umbrella"], presence=True) == {False}
    assert _claims(["The umbrella is at the entrance."], ["umbrella"], presence=True) == {True}
    assert _claims(["I can see the umbrella."], ["umbrella"], presence=True) == {True}
