"""The agent loop with the scripted planner and a sequential stand-in executor
(the real executor's tests live in tests/engine): stop conditions, invalid
steps fed back, memory events, and the run folder."""

from __future__ import annotations

import json

import pytest

from omniact_sdk.actions import CallOutcome, ResultCode, StepFeedback
from omniact_sdk.agent import Agent
from omniact_sdk.planners.scripted import ScriptedPlanner
from omniact_sdk.runtime import Runtime
from omniact_sdk.trace import RunTrace, new_run_dir


class SequentialExecutor:
    def __init__(self, runtime):
        self.runtime = runtime

    def execute(self, step):
        outcomes = [CallOutcome(call=b.call, result=b.skill.execute(b.params, self.runtime.context()))
                    for b in step.calls]
        return StepFeedback(outcomes=outcomes)


class AskingPlanner:
    def reset(self):
        pass

    def next_step(self, context):
        from omniact_sdk.actions import PlannerStep

        return PlannerStep(needs_human_input=True, user_question="Which light?")


class BadPlanner:
    calls = 0

    def reset(self):
        pass

    def next_step(self, context):
        from omniact_sdk.actions import PlannerStep, SkillCall

        self.calls += 1
        if context.history:
            assert "unknown skill" in (context.last_feedback.error or "")
        return PlannerStep(next_step=SkillCall(action="teleport", parameters={}))


@pytest.fixture
def runtime(make_plugin_host):
    with Runtime(host=make_plugin_host()) as rt:
        yield rt


def test_scripted_run_traces_every_step(runtime, tmp_path):
    memory = runtime.make_memory(backend="memory")
    planner = ScriptedPlanner(calls=[{"action": "speak", "parameters": {"message": "first"}},
                                     {"action": "speak", "parameters": {"message": "All done."}}])
    events = []
    agent = Agent(runtime, planner, SequentialExecutor(runtime), memory=memory, on_event=events.append)
    run_dir = new_run_dir("say two things", root=tmp_path)
    result = agent.handle("say two things", trace=RunTrace(run_dir, "say two things"))
    assert result.outcome == "done" and result.final_report == "All done." and result.steps == 3
    meta = json.loads((run_dir / "run.json").read_text())
    assert meta["outcome"] == "done" and meta["final_report"] == "All done." and meta["finished"]
    steps = [json.loads(line) for line in (run_dir / "steps.jsonl").read_text().splitlines()]
    assert [s["step_number"] for s in steps] == [1, 2, 3]
    assert steps[0]["outcomes"][0]["result"]["code"] == "OK"
    assert steps[-1]["planner_step"]["next_step"] is None
    assert [e.kind for e in events][0] == "request" and events[-1].kind == "done"
    assert memory.stats()["events"] >= 5  # request + 3 planner steps + 2 results


def test_question_stops_the_loop(runtime):
    result = Agent(runtime, AskingPlanner(), SequentialExecutor(runtime)).handle("turn it on")
    assert result.outcome == "needs_human" and result.question == "Which light?"


def test_invalid_steps_are_fed_back_then_give_up(runtime):
    planner = BadPlanner()
    result = Agent(runtime, planner, SequentialExecutor(runtime), max_invalid=3).handle("fly")
    assert result.outcome == "error" and planner.calls == 3
    assert "invalid" in result.error


def test_step_limit(runtime):
    planner = ScriptedPlanner(calls=[{"action": "speak", "parameters": {"message": str(i)}} for i in range(10)])
    result = Agent(runtime, planner, SequentialExecutor(runtime), max_steps=4).handle("count")
    assert result.outcome == "step_limit" and result.steps == 4


def test_empty_request_is_refused(runtime):
    with pytest.raises(ValueError):
        Agent(runtime, AskingPlanner(), SequentialExecutor(runtime)).handle("  ")


def test_run_dirs_are_never_reused(tmp_path):
    a, b = new_run_dir("same", root=tmp_path), new_run_dir("same", root=tmp_path)
    assert a != b and (a / "frames").is_dir()
