"""Standing instructions become rules that change what is done: defaults fill
what a request leaves open, prohibitions refuse a call whichever planner made
it (the agent loop's constraint guard), and unreadable sentences change nothing."""

from __future__ import annotations

from datetime import datetime
from typing import Any

import pytest

from omniact_sdk.actions import CallOutcome, SkillCall, SkillResult, StepFeedback
from omniact_sdk.planners.rules import ConstraintGuard, compile_rules

pytest.importorskip("numpy")


@pytest.fixture(scope="module")
def parser() -> Any:
    from omniact_sdk.nlu.encoder import default_encoder
    from omniact_sdk.planners.intent.semantic import SemanticParser
    from omniact_sdk.plugins import PluginHost

    from .test_understanding import WORLD

    registry = PluginHost().skills()
    if registry.find("control_light") is None or registry.find("play_audio") is None:
        pytest.skip("the iot_mqtt plugin is not installed")
    return SemanticParser(registry, WORLD, default_encoder())


def _call(skill: str, **params: Any) -> SkillCall:
    return SkillCall(action=skill, parameters=params)


def test_a_liked_level_becomes_the_default(parser: Any) -> None:
    (rule,) = compile_rules(["I like the living room light at 30%"], parser)
    assert rule.kind == "default" and rule.skill == "control_light"
    assert rule.when == {"device": "living room light"} and rule.values == {"brightness": 30}
    guard = ConstraintGuard([rule])
    filled = guard.check(_call("control_light", device="living room light", action="on"))
    assert filled.call.parameters["brightness"] == 30 and filled.filled_by == [rule]
    said = guard.check(_call("control_light", device="living room light", action="on", brightness=80))
    assert said.call.parameters["brightness"] == 80  # what the request says wins
    other = guard.check(_call("control_light", device="entrance light", action="on"))
    assert "brightness" not in other.call.parameters
    off = guard.check(_call("control_light", device="living room light", action="off"))
    assert "brightness" not in off.call.parameters  # a default is for a call that starts something


def test_a_prohibition_with_a_time_of_day(parser: Any) -> None:
    (rule,) = compile_rules(["No music after 22:00"], parser)
    assert rule.kind == "forbid" and rule.skill == "play_audio" and rule.after == 22 * 60
    assert rule.before == 6 * 60  # an evening ban holds through the night
    late = ConstraintGuard([rule], clock=lambda: datetime(2026, 12, 15, 23, 5))
    early = ConstraintGuard([rule], clock=lambda: datetime(2026, 12, 15, 18, 0))
    music = _call("play_audio", action="play", audio_type="music")
    verdict = late.check(music)
    assert verdict.refused_by is rule and "No music after 22:00" in verdict.message
    assert early.check(music).refused_by is None
    assert late.check(_call("play_audio", action="stop")).refused_by is None
    after_midnight = ConstraintGuard([rule], clock=lambda: datetime(2026, 12, 16, 0, 30))
    assert after_midnight.check(music).refused_by is rule


def test_never_refuses_the_matching_call(parser: Any) -> None:
    (rule,) = compile_rules(["Never turn on the air conditioner"], parser)
    guard = ConstraintGuard([rule])
    assert guard.check(_call("control_air_conditioner", action="on")).refused_by is rule
    assert guard.check(_call("control_air_conditioner", action="off")).refused_by is None


def test_sentences_without_a_readable_rule_make_none(parser: Any) -> None:
    assert compile_rules(["My son can't have gluten", "the cat sleeps in the study", "", "🙂"], parser) == []


def test_a_plain_request_in_the_history_is_not_a_rule(parser: Any) -> None:
    # Read from a raw history, "play some music" at 3 pm must not lift the night ban, nor become one.
    rules = compile_rules(["Please never play music after 10 pm, the neighbours complain.", "Play some music.",
                           "Turn on the living room light."], parser)
    assert [(r.kind, r.skill) for r in rules] == [("forbid", "play_audio")]


def test_a_reason_and_a_condition_are_not_part_of_the_call(parser: Any) -> None:
    (rule,) = compile_rules(["When you put music on for me, keep it at volume 25, I have sensitive ears."], parser)
    assert (rule.kind, rule.skill, dict(rule.values)) == ("default", "play_audio", {"volume": 25})
    (rule,) = compile_rules(["Do not drive to the kitchen while the floor is being redone, it stays off limits."],
                            parser)
    assert (rule.kind, rule.skill, dict(rule.when)) == ("forbid", "navigate_to", {"target_location": "kitchen"})


@pytest.mark.parametrize("later", [
    "The neighbours moved out, so you can play music late again.",
    "Forget what I said about the music.",
])
def test_a_later_sentence_lifts_a_ban(parser: Any, later: str) -> None:
    assert compile_rules(["Please never play music after 10 pm, the neighbours complain.", later], parser) == []


def test_a_permission_lifts_only_the_ban_it_names(parser: Any) -> None:
    rules = compile_rules(["Never put the book in the basket.", "Don't turn on the air conditioner.",
                           "You can put the book in the basket now."], parser)
    assert [(r.kind, r.skill) for r in rules] == [("forbid", "control_air_conditioner")]


@pytest.mark.parametrize("later, value", [
    ("Actually, make my living room light 50 percent from now on.", 50),
    ("30 percent is too dark now, I prefer 45.", 45),
])
def test_a_later_value_replaces_the_older(parser: Any, later: str, value: int) -> None:
    (rule,) = compile_rules(["I like the living room light at 30 percent.", later], parser)
    assert rule.kind == "default" and rule.values == {"brightness": value}


def test_a_moved_curfew_keeps_the_ban_with_the_new_time(parser: Any) -> None:
    (rule,) = compile_rules(["Please never play music after 10 pm.",
                             "Let's move the music curfew to 11 pm instead of 10."], parser)
    assert rule.kind == "forbid" and rule.after == 23 * 60
    half_past_ten = ConstraintGuard([rule], clock=lambda: datetime(2026, 12, 15, 22, 30))
    assert half_past_ten.check(_call("play_audio", action="play", audio_type="music")).refused_by is None


def test_the_agent_refuses_a_prohibited_call_from_any_planner(make_plugin_host: Any) -> None:
    from omniact_sdk.agent import Agent
    from omniact_sdk.memory.events import Preference
    from omniact_sdk.planners.scripted import ScriptedPlanner
    from omniact_sdk.plugins import PluginHost
    from omniact_sdk.runtime import Runtime

    host = PluginHost()
    if host.skills().find("control_air_conditioner") is None:
        pytest.skip("the iot_mqtt plugin is not installed")
    ran: list[SkillCall] = []

    class Recorder:
        def execute(self, step: Any) -> StepFeedback:
            ran.extend(b.call for b in step.calls)
            return StepFeedback(outcomes=[CallOutcome(call=b.call, result=SkillResult.success("ok"))
                                          for b in step.calls])

    with Runtime(host=host) as runtime:
        memory = runtime.make_memory(backend="memory")
        memory.record(Preference(content="Never turn on the air conditioner", category="hard_preference"))
        planner = ScriptedPlanner(calls=[{"action": "control_air_conditioner", "parameters": {"action": "on"}},
                                         {"action": "speak", "parameters": {"message": "done"}}])
        events: list[Any] = []
        result = Agent(runtime, planner, Recorder(), memory=memory, on_event=events.append).handle("cool it down")
    assert [c.action for c in ran] == ["speak"]  # the air conditioner never ran
    refused = result.history[0].outcomes[0].result
    assert refused.code.value == "REJECTED" and "Never turn on the air conditioner" in refused.message
    assert any(e.kind == "refused" for e in events)


def test_it_in_the_next_sentence_is_what_the_sentence_before_named(parser: Any) -> None:
    (rule,) = compile_rules(["That living room lamp at full blast hurts my old eyes, love. Whenever you switch it on, "
                             "half is plenty."], parser)
    assert (rule.kind, dict(rule.when), dict(rule.values)) == ("default", {"device": "living room light"},
                                                                {"brightness": 50})


def test_a_habit_with_its_amount_in_another_piece(parser: Any) -> None:
    (rule,) = compile_rules(["When you put the heating on, twenty-two is my number."], parser)
    assert rule.skill == "control_air_conditioner" and rule.values == {"temperature": 22}
    assert "action" not in rule.values  # the verb says which calls, it sets nothing


def test_never_above_a_limit(parser: Any) -> None:
    (rule,) = compile_rules(["Whatever anyone tells you, the water heater never goes above fifty."], parser)
    assert rule.kind == "forbid" and dict(rule.limits) == {"option_text": (">", 50.0)}
    guard = ConstraintGuard([rule])
    hot = _call("set_home_mode", device=rule.when["device"], option_text="65°C")
    warm = _call("set_home_mode", device=rule.when["device"], option_text="45°C")
    assert guard.check(hot).refused_by is rule and guard.check(warm).refused_by is None


def test_leave_it_off_bans_switching_it_on(parser: Any) -> None:
    (rule,) = compile_rules(["The entrance light shines straight into the neighbours' bedroom. "
                             "After eleven at night, leave it off."], parser)
    assert rule.kind == "forbid" and dict(rule.when) == {"device": "entrance light", "action": "on"}
    assert (rule.after, rule.before) == (23 * 60, 6 * 60)


def test_a_standing_default_fills_what_the_planner_would_ask_for(parser: Any) -> None:
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.intent import IntentPlanner

    from .test_understanding import WORLD

    (rule,) = compile_rules(["When I ask you to move my pillbox, it goes on the tray, not the table."], parser)
    assert (dict(rule.when), dict(rule.values)) == ({"item_name": "pillbox"}, {"target": "tray"})
    guard = ConstraintGuard([rule])
    planner = IntentPlanner(world=WORLD)
    asked = planner.next_step(PlanningContext(request="Move my pillbox", registry=parser.registry, world=WORLD))
    assert asked.needs_human_input  # without the rule: where to?
    planner.reset()
    step = planner.next_step(PlanningContext(request="Move my pillbox", registry=parser.registry, world=WORLD,
                                             extra={"standing": guard.standing}))
    assert [(c.action, c.parameters.get("item_name"), c.parameters.get("target")) for c in step.calls] == [
        ("pick_and_place", "pillbox", "tray")]


def test_a_ban_on_a_modifier_runs_the_call_without_it(parser: Any) -> None:
    (rule,) = compile_rules(["Whatever you do, don't put the aircon fan on high."], parser)
    assert rule.kind == "forbid" and dict(rule.when) == {"fan_speed": "high"} and rule.drops == ("fan_speed",)
    verdict = ConstraintGuard([rule]).check(_call("control_air_conditioner", action="cool", temperature=23,
                                                  fan_speed="high"))
    assert verdict.refused_by is None and verdict.dropped_by == [rule]
    assert dict(verdict.call.parameters) == {"action": "cool", "temperature": 23}


def test_keep_out_of_a_room_and_a_permission_to_use_again(parser: Any) -> None:
    (rule,) = compile_rules(["They're re-tiling the kitchen floor. Keep the robot out of the kitchen."], parser)
    assert (rule.kind, rule.skill, dict(rule.when)) == ("forbid", "navigate_to", {"target_location": "kitchen"})
    assert compile_rules(["Don't switch on the reading desk light - the bulb flickers.",
                          "New bulb is in! Desk light's good to use."], parser) == []


def test_actually_make_that_a_new_amount(parser: Any) -> None:
    (rule,) = compile_rules(["Desk light at 30 percent when I'm working, please.",
                             "Actually, make that 60 - thirty is far too dim for marking essays."], parser)
    assert rule.kind == "default" and rule.values == {"brightness": 60}


def _routine_guard(parser: Any, sentences: list[str]) -> ConstraintGuard:
    from omniact_sdk.planners.rule_reading import similarity

    return ConstraintGuard(compile_rules(sentences, parser), similar=similarity(parser))


def _plan(parser: Any, request: str, guard: ConstraintGuard) -> list[tuple[str, dict[str, Any]]]:
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.intent import IntentPlanner

    from .test_understanding import WORLD

    planner = IntentPlanner(world=WORLD)
    planner.next_step(PlanningContext(request=request, registry=parser.registry, world=WORLD,
                                      extra={"standing": guard.standing, "routine": guard.routine}))
    assert planner.plan is not None
    return [(c.action, dict(c.parameters)) for c in planner.plan.calls]


def test_words_of_the_users_own_stand_for_the_calls_they_said(parser: Any) -> None:
    guard = _routine_guard(parser, ["Heads up: 'movie night' here means the house goes into movie mode and the "
                                    "living room light drops to 15%."])
    (rule,) = guard.rules
    assert rule.kind == "routine" and rule.trigger == "movie night"
    calls = _plan(parser, "Right, it's movie night - sort the flat out.", guard)
    assert ("control_light", {"device": "living room light", "action": "on", "brightness": 15}) in calls
    assert any(a == "set_home_mode" and p.get("option_text") == "movie" for a, p in calls)


def test_a_summons_goes_where_the_user_said_they_would_be(parser: Any) -> None:
    guard = _routine_guard(parser, ["When I call you, I'll be in the kitchen - that's where I work."])
    ((action, params),) = _plan(parser, "Robot, come here.", guard)
    assert (action, params["target_location"]) == ("navigate_to", "kitchen")
    # A request the planner understands on its own is not a routine.
    assert _plan(parser, "Go to the living room.", guard)[0][1]["target_location"] == "living room"


def test_a_newer_meaning_for_the_same_words_replaces_the_older(parser: Any) -> None:
    guard = _routine_guard(parser, ["If I ever ask for something to fall asleep to, I mean white noise.",
                                    "Actually, if I ask for something to fall asleep to, I mean rain sounds."])
    (rule,) = guard.rules
    assert _plan(parser, "Play me something to fall asleep to.", guard) == [
        ("play_audio", {"action": "play", "audio_type": "rain"})]


def test_a_when_clause_that_is_itself_a_request_stays_a_default(parser: Any) -> None:
    (rule,) = compile_rules(["When I ask you to cool the house, twenty-four degrees, please."], parser)
    assert rule.kind == "default" and rule.values.get("temperature") == 24
