"""The intent planner's closed loop against a small executing world: retries
after re-observing, gives up cleanly, and reports only what was observed."""

from __future__ import annotations

from typing import Any

from omniact_sdk.actions import ResultCode
from omniact_sdk.planners.intent import IntentPlanner


L3 = ("Check whether it is going to rain today, turn on the entrance light, go to the entrance area "
      "and check whether the umbrella is still there, then report the result to me.")


def test_report_says_what_was_observed_not_what_was_asked(registry: Any, loop: Any, make_home: Any) -> None:
    home = make_home()
    home.where["umbrella"] = "bedroom"  # someone took it away
    trace = loop(IntentPlanner(), L3, registry, home)
    assert [c.action for c in trace.calls] == ["query_weather_api", "control_light", "navigate_to",
                                               "get_observation", "speak"]
    report = trace.spoken[-1]
    assert "umbrella is not at the entrance" in report
    assert "light rain expected from 3 pm" in report  # from the weather result's data


def test_report_when_the_umbrella_is_there(registry: Any, loop: Any, make_home: Any) -> None:
    trace = loop(IntentPlanner(), L3, registry, make_home())
    assert "umbrella is at the entrance" in trace.spoken[-1]
    assert "not" not in trace.spoken[-1].split("umbrella")[1][:12]


def test_failed_physical_step_is_retried_after_observing(registry: Any, loop: Any, make_home: Any) -> None:
    home = make_home(failures={"navigate_to": [ResultCode.PREEMPTED]})
    trace = loop(IntentPlanner(max_retries=2), "go to the entrance and check whether the umbrella is still there",
                 registry, home)
    actions = [c.action for c in trace.calls]
    assert actions == ["navigate_to", "get_observation", "navigate_to", "get_observation", "speak"]
    assert trace.calls[1].parameters == {"target": "entrance"}  # re-observe what the failed step aimed at
    assert "umbrella is at the entrance" in trace.spoken[-1]


def test_gives_up_after_the_retry_limit_and_skips_what_depended_on_it(registry: Any, loop: Any, make_home: Any) -> None:
    home = make_home(failures={"navigate_to": [ResultCode.FAILED] * 5})
    trace = loop(IntentPlanner(max_retries=1), L3, registry, home)
    actions = [c.action for c in trace.calls]
    assert actions.count("navigate_to") == 2  # first try + one retry
    assert actions[-1] == "speak"
    # the umbrella check at the entrance would look at the wrong room: skipped, and said so
    assert actions.count("get_observation") == 1  # only the re-observation before the retry
    report = trace.spoken[-1]
    assert "could not go to the entrance after 2 attempts" in report
    assert "did not check the umbrella because" in report
    assert "umbrella is" not in report


def test_rejected_physical_step_is_not_retried(registry: Any, loop: Any, make_home: Any) -> None:
    home = make_home(failures={"pick_and_place": [ResultCode.REJECTED]})
    trace = loop(IntentPlanner(), "put the pillbox from the tray into the basket", registry, home)
    assert [c.action for c in trace.calls] == ["pick_and_place", "speak"]  # failure is reported
    assert "could not move the pillbox" in trace.spoken[-1]


def test_cyber_failure_is_reported_not_retried(registry: Any, loop: Any, make_home: Any) -> None:
    home = make_home(failures={"control_light": [ResultCode.UNAVAILABLE]})
    trace = loop(IntentPlanner(), "turn on the entrance light", registry, home)
    assert [c.action for c in trace.calls] == ["control_light", "speak"]
    assert "could not turn on the entrance light" in trace.spoken[-1]
    assert "unavailable" in trace.spoken[-1]


def test_plain_command_that_works_ends_without_a_report(registry: Any, loop: Any, make_home: Any) -> None:
    trace = loop(IntentPlanner(), "turn on the entrance light", registry, make_home())
    assert [c.action for c in trace.calls] == ["control_light"]
    assert trace.steps[-1].is_final


def test_report_policy_always_and_never(registry: Any, loop: Any, make_home: Any) -> None:
    trace = loop(IntentPlanner(report="always"), "turn on the entrance light", registry, make_home())
    assert [c.action for c in trace.calls] == ["control_light", "speak"]
    trace = loop(IntentPlanner(report="never"), L3, registry, make_home())
    assert "speak" not in [c.action for c in trace.calls]


def test_unmatched_clause_asks_before_anything_runs_and_a_reply_resolves_it(registry: Any, loop: Any, make_home: Any) -> None:
    planner = IntentPlanner()
    home = make_home()
    request = "turn on the kitchen light and go to the entrance"
    trace = loop(planner, request, registry, home)
    assert trace.calls == [] and trace.question is not None
    assert "kitchen light" in trace.question
    trace = loop(planner, request, registry, home, extra={"user_reply": "turn on the entrance light"})
    assert [c.action for c in trace.calls] == ["navigate_to", "control_light"]


def test_missing_feedback_is_not_taken_as_success(registry: Any) -> None:
    from omniact_sdk.planners.base import PlanningContext

    planner = IntentPlanner()
    ctx = PlanningContext(request="go to the entrance", registry=registry)
    first = planner.next_step(ctx)
    assert first.calls[0].action == "navigate_to"
    ctx.step_number = 2
    second = planner.next_step(ctx)  # the loop appended no feedback
    assert second.calls[0].action == "speak"
    assert "no confirmation" in second.calls[0].parameters["message"]


def test_step_numbers_follow_the_loop(registry: Any, loop: Any, make_home: Any) -> None:
    trace = loop(IntentPlanner(), L3, registry, make_home())
    numbers = [s.calls[0].step_number for s in trace.steps if s.calls]
    assert numbers == list(range(1, len(numbers) + 1))


def test_world_from_the_context_overrides_the_default(registry: Any, loop: Any, make_home: Any) -> None:
    world = {"places": ["garage"], "objects": ["umbrella"], "devices": ["garage light"]}
    home = make_home(where={"umbrella": "garage"})
    trace = loop(IntentPlanner(), "go to the garage and check whether the umbrella is still there",
                 registry, home, world=world)
    assert trace.calls[0].parameters["target_location"] == "garage"
    assert "umbrella is at the garage" in trace.spoken[-1]
