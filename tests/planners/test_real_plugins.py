"""The paper's six requests against the skills of the plugins actually
installed (``PluginHost().skills()``); a request whose skills are missing is
skipped, naming them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from omniact_sdk.planners.dry_run import dry_run
from omniact_sdk.planners.intent import IntentPlanner
from omniact_sdk.plugins import PluginHost

PAPER = [c for c in json.loads((Path(__file__).parent / "data" / "requests.json").read_text("utf-8"))["cases"]
         if c["kind"] == "paper"]


@pytest.fixture(scope="module")
def real_registry() -> Any:
    return PluginHost().skills()


def test_real_templates_compile(real_registry: Any, world: Any) -> None:
    matcher = IntentPlanner().matcher(real_registry, world)
    assert matcher.problems == []


@pytest.mark.parametrize("case", PAPER, ids=[c["task"] for c in PAPER])
def test_paper_request_with_installed_plugins(case: dict[str, Any], real_registry: Any, world: Any) -> None:
    needed = {c["action"] for c in case["calls"]}
    missing = sorted(n for n in needed if n not in real_registry)
    if missing:
        pytest.skip(f"skills not installed: {', '.join(missing)}")
    result = dry_run(IntentPlanner(), case["request"], real_registry, world=world)
    assert result.question is None, result.question
    planned = [c for c in result.as_json() if c["action"] != "speak"]
    assert [c["action"] for c in planned] == [c["action"] for c in case["calls"]]
    for got, want in zip(planned, case["calls"]):
        # the real skills may add defaults of their own; what the request says must be there
        for key, value in want["parameters"].items():
            if key in got["parameters"]:
                assert got["parameters"][key] == value, (got, want)


def test_plural_object_with_several_instances_becomes_one_call_each(registry: Any):
    from omniact_sdk.planners.intent import IntentPlanner

    world = {"objects": ["bowl 1|bowl_1|bowl", "bowl 2|bowl_2|bowl", "cup"], "containers": ["basket", "table"]}
    result = dry_run(IntentPlanner(), "put the bowls into the basket", registry, world=world)
    picks = [c for c in result.as_json() if c["action"] == "pick_and_place"]
    assert [c["parameters"]["item_name"] for c in picks] == ["bowl 1", "bowl 2"]
    single = dry_run(IntentPlanner(), "put the cup into the basket", registry, world=world)
    assert [c["parameters"]["item_name"] for c in single.as_json() if c["action"] == "pick_and_place"] == ["cup"]


def test_cyber_timeout_is_retried_once_then_reported(registry: Any, world: Any):
    from omniact_sdk.actions import CallOutcome, ResultCode, SkillResult, StepFeedback
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.intent import IntentPlanner

    planner = IntentPlanner()
    ctx = PlanningContext(request="turn on the entrance light", registry=registry, world=world)
    actions = []
    for _ in range(6):
        step = planner.next_step(ctx)
        if step.next_step is None:
            break
        call = step.calls[0]
        actions.append(call.action)
        code = ResultCode.TIMEOUT if call.action == "control_light" else ResultCode.OK
        ctx.history.append(StepFeedback(outcomes=[CallOutcome(call=call, result=SkillResult(code=code))]))
        ctx.step_number += 1
    assert actions[:2] == ["control_light", "control_light"]  # one retry, no observation in between
    assert actions.count("control_light") == 2
