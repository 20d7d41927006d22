"""Hierarchical memory behaviour: boundaries, compression, reflections,
strategies and the hard token budget."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from omniact_sdk.actions import CallOutcome, PlannerStep, ResultCode, SkillResult
from omniact_sdk.memory import (STRATEGIES, BoundaryDetector, Category, Failure, HierarchicalMemory, Note,
                                Observation, PlannerStepEvent, Preference, SkillResultEvent, UserRequest)
from omniact_sdk.memory.compressor import EPISODIC_KEYS
from omniact_sdk.memory.records import ReflectionKind


def _mem(**kw) -> HierarchicalMemory:
    return HierarchicalMemory(**kw)


def test_strategies_are_the_papers_ablations():
    assert list(STRATEGIES) == ["raw", "sliding_window", "turn_summary", "episodic", "full"]
    with pytest.raises(ValueError, match="unknown memory strategy 'newest'.*raw"):
        HierarchicalMemory(strategy="newest")


@pytest.mark.parametrize("events, trigger", [
    ([SkillResultEvent(skill="navigate_to", code="OK", subtask_done=True)], "subtask_done"),
    ([PlannerStepEvent(reasoning="all done", final=True)], "subtask_done"),
    ([SkillResultEvent(skill="pick_and_place", code="PREEMPTED", message="object dropped")], "failure"),
    ([Failure(what="the mug slipped")], "failure"),
    ([Observation(text="the door is now open", state_change=True)], "state_change"),
])
def test_boundary_after_event_closes_the_segment(events, trigger, t0):
    mem = _mem()
    mem.record(UserRequest(text="Bring me the mug.", timestamp=t0))
    for i, e in enumerate(events):
        mem.record(e.model_copy(update={"timestamp": t0 + 10 + i}))
    [summary] = mem.summaries()
    assert summary.trigger == trigger
    assert (summary.start_event, summary.end_event) == (1, 2)
    assert len(mem.open_segment) == 0


def test_boundaries_before_event_topic_idle_and_size(t0):
    mem = _mem(boundaries=BoundaryDetector(idle_gap_s=600, max_events=3))
    mem.record(Note(text="Aisle 3 checked.", topic="shelf", timestamp=t0))
    mem.record(Note(text="Audit done.", topic="audit", timestamp=t0 + 60))  # topic change
    mem.record(Note(text="Audit again.", topic="audit", timestamp=t0 + 2000))  # idle gap
    for i in range(4):
        mem.record(Note(text=f"Audit line {i}.", topic="audit", timestamp=t0 + 2010 + i))  # size limit at 3
    assert [s.trigger for s in mem.summaries()] == ["topic_change", "idle_gap", "size_limit"]


def test_new_request_on_another_subject_is_a_topic_change(t0):
    mem = _mem()
    mem.record(UserRequest(text="Turn on the kitchen light please.", timestamp=t0))
    mem.record(UserRequest(text="Turn the kitchen light brighter.", timestamp=t0 + 5))
    assert mem.summaries() == []
    mem.record(UserRequest(text="What's the weather in Lisbon tomorrow?", timestamp=t0 + 10))
    assert [s.trigger for s in mem.summaries()] == ["topic_change"]


def test_episodic_summary_has_the_paper_keys_and_keeps_evidence(t0):
    mem = _mem()
    step = PlannerStep.model_validate({"current_step_analysis": {"next_action_reasoning": "fetch it"},
                                       "next_step": {"action": "pick_and_place",
                                                     "parameters": {"item_name": "mug", "source": "table",
                                                                    "target": "tray"}}})
    outcome = CallOutcome(call=step.calls[0], result=SkillResult.failure(ResultCode.PREEMPTED, "mug slipped"),
                          state_update="mug is on the table")
    mem.record(UserRequest(text="Put the mug on the tray. I never want the blue mug used.", timestamp=t0))
    mem.record(PlannerStepEvent.from_step(step, timestamp=t0 + 1))
    mem.record(SkillResultEvent.from_outcome(outcome, timestamp=t0 + 30))
    [s] = mem.summaries()
    assert set(EPISODIC_KEYS) <= set(s.summary)
    assert s.summary["source_turn_range"] == "events 1-3"
    assert s.summary["actions_or_skills"] == ["pick_and_place PREEMPTED"]
    assert "I never want the blue mug used." in s.summary["evidence_snippets"]
    assert s.summary["timestamp"].startswith("2026-03-02 08:00Z")
    assert "mug slipped" in s.summary["outcome"]


def test_conflicting_preferences_are_both_kept(t0):
    mem = _mem()
    mem.record(Preference(content="no sugar in anything", category="hard_preference", timestamp=t0))
    for i in range(50):
        mem.record(Note(text=f"Inventory line {i}: sugar packets counted.", topic="inventory", timestamp=t0 + 60 * i))
    mem.record(UserRequest(text="Lately I want something flavored in the afternoon.", timestamp=t0 + 4000))
    mem.record(PlannerStepEvent(reasoning="ok", final=True, timestamp=t0 + 4001))
    prefs = mem.reflections(ReflectionKind.PREFERENCE)
    assert [p.content for p in prefs] == ["no sugar in anything",
                                          "Lately I want something flavored in the afternoon."]
    ctx = mem.context("Bring me a drink.")
    section = ctx.sections["constraints"].text
    assert section.index("no sugar in anything") < section.index("something flavored")


def test_identical_preference_is_stored_once_and_supersede_is_explicit(t0):
    mem = _mem()
    a = mem.add_reflection("No sugar.", category="hard_preference", timestamp=t0)
    b = mem.add_reflection("no sugar", category="hard_preference", timestamp=t0 + 9)
    assert a == b and len(mem.reflections()) == 1
    c = mem.add_reflection("Sugar is fine again.", category="hard_preference", supersedes=a, timestamp=t0 + 10)
    assert [r.id for r in mem.reflections()] == [c]
    assert "No sugar" not in mem.context("drink").text
    with pytest.raises(ValueError, match="no active reflection"):
        mem.add_reflection("x", supersedes=999)


def test_failure_becomes_a_lesson_retrieved_when_relevant(t0):
    mem = _mem()
    mem.record(Failure(what="the mug slipped from the gripper", skill="pick_and_place",
                       root_cause="grasped by the rim", corrective_strategy="grasp the mug by the handle",
                       preempted=True, timestamp=t0))
    mem.record(Failure(what="the weather API timed out", skill="query_weather_api",
                       corrective_strategy="retry once after 5 s", timestamp=t0 + 10))
    for i in range(30):
        mem.record(Note(text=f"Display tile {i} refreshed.", topic="display", timestamp=t0 + 100 + i))
    roomy = mem.context("Put the mug in the sink.")
    assert "grasp the mug by the handle" in roomy.sections["lessons"].text
    # with room for one lesson, the relevant one wins over the newer, unrelated one
    tight = mem.context("Put the mug in the sink.", budget_tokens=100)
    lessons = tight.sections["lessons"].text
    assert "grasp the mug by the handle" in lessons
    assert "weather" not in lessons


def test_priors_from_the_skill_registry_are_idempotent():
    from omniact_sdk.plugins import PluginHost

    registry = PluginHost(autoload=False).skills()
    mem = _mem()
    assert mem.add_skill_priors(registry) == len(registry)
    assert mem.add_skill_priors(registry) == 0
    ctx = mem.context("please store_memory that I like tea")
    assert "store_memory(content, scope, category)" in ctx.sections["skills"].text


def test_constraints_always_included_even_when_unrelated(t0):
    mem = _mem(budget_tokens=600)
    mem.record(Preference(content="my father uses a wheelchair; keep hallways clear", category="hard_preference",
                          timestamp=t0))
    rng = random.Random(1)
    for i in range(200):
        mem.record(Note(text=" ".join(rng.choice(["shelf", "audit", "tea", "box", "aisle", "label"])
                                      for _ in range(60)), topic=rng.choice("abc"), timestamp=t0 + 60 * (i + 1)))
    ctx = mem.context("Play some jazz.")
    assert ctx.tokens <= 600
    assert "wheelchair" in ctx.text
    assert ctx.dropped > 0


def test_sliding_window_holds_the_last_ten_events_and_raw_holds_all(t0):
    mem = _mem()
    for i in range(25):
        mem.record(Note(text=f"Status line {i}. " + "Every device reported normal values. " * 8,
                        timestamp=t0 + i))
    window = mem.context("x", strategy="sliding_window")
    assert window.included_ids == tuple(f"event:{i}" for i in range(16, 26))
    assert len(mem.context("x", strategy="raw").included_ids) == 25
    assert mem.context("x", strategy="turn_summary").tokens < mem.context("x", strategy="raw").tokens / 3


def _random_event(rng: random.Random, ts: float):
    words = ["mug", "tea", "kitchen", "shelf", "light", "sugar", "robot", "door", "audit", "tray"]
    text = " ".join(rng.choice(words) for _ in range(rng.randint(1, 120))) + "."
    kind = rng.randrange(6)
    if kind == 0:
        return UserRequest(text=text, timestamp=ts)
    if kind == 1:
        return PlannerStepEvent(reasoning=text, actions=["speak(message='hi')"], final=rng.random() < 0.3,
                                timestamp=ts)
    if kind == 2:
        return SkillResultEvent(skill="speak", code=rng.choice(["OK", "OK", "TIMEOUT"]), message=text[:200],
                                timestamp=ts)
    if kind == 3:
        return Preference(content=text[:300], category=rng.choice(list(Category)), timestamp=ts)
    if kind == 4:
        return Failure(what=text[:200], corrective_strategy="retry", timestamp=ts)
    return Note(text=text, topic=rng.choice(["", "a", "b"]), timestamp=ts)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), budget=st.integers(256, 3000), n=st.integers(1, 120))
def test_budgeted_strategies_never_exceed_the_budget(seed, budget, n):
    rng = random.Random(seed)
    mem = _mem(budget_tokens=budget)
    for i in range(n):
        mem.record(_random_event(rng, 1772438400.0 + 30 * i))
    for name in ("episodic", "full"):
        ctx = mem.context("bring the tea mug to the kitchen", strategy=name)
        assert ctx.tokens <= budget
        assert ctx.tokens == mem.counter.count(ctx.text)
        assert len(set(ctx.included_ids)) == len(ctx.included_ids)


def test_a_real_tokenizer_that_is_not_additive_is_still_bounded(t0):
    from omniact_sdk.memory import CallableTokenCounter

    # counts characters / 3: not additive over lines, so the trimming path runs
    counter = CallableTokenCounter(lambda s: (len(s) + 2) // 3, "chars/3")
    mem = _mem(budget_tokens=300, token_counter=counter)
    for i in range(60):
        mem.record(Note(text=f"note number {i} about the kitchen shelf and the tea " * 3, topic=str(i % 3),
                        timestamp=t0 + i))
    ctx = mem.context("kitchen tea")
    assert ctx.tokens == counter.count(ctx.text) <= 300


def test_record_accepts_json_dicts_and_rejects_unknown_kinds(t0):
    mem = _mem()
    assert mem.record({"kind": "note", "text": "hello", "timestamp": t0}) == 1
    with pytest.raises(ValueError):
        mem.record({"kind": "gossip", "text": "x"})


def test_open_memory_uses_the_registered_backends(tmp_path):
    from omniact_sdk.memory import open_memory
    from omniact_sdk.plugins import PluginHost

    host = PluginHost(autoload=False)
    mem = open_memory(host, "sqlite", options={"path": str(tmp_path / "m.db")}, budget_tokens=1000)
    assert mem.budget_tokens == 1000 and (tmp_path / "m.db").exists()
    mem.close()
    with pytest.raises(ValueError, match="unknown memory backend 'redis'.*memory, sqlite"):
        open_memory(host, "redis")
