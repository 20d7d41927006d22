"""Memory that reads by meaning: durable statements without cue words,
revocation and supersession, conflicts, one lesson per failure, retrieval by
similarity, and the fallbacks (no model, an older store)."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

pytest.importorskip("numpy")

from omniact_sdk.memory import HierarchicalMemory, SQLiteStore  # noqa: E402
from omniact_sdk.memory.events import Failure, Note, SkillResultEvent, UserRequest  # noqa: E402
from omniact_sdk.memory.hierarchical import redact_retired  # noqa: E402
from omniact_sdk.memory.durable import DurableReader, split_clauses  # noqa: E402
from omniact_sdk.memory.meaning import polarity, relation, revocation_subject  # noqa: E402
from omniact_sdk.memory.records import ReflectionKind  # noqa: E402

T0 = 1_780_000_000.0


def _said(mem: HierarchicalMemory, text: str, t: float, speaker: str = "user") -> None:
    mem.record(UserRequest(text=text, timestamp=t, speaker=speaker))


def _rules(mem: HierarchicalMemory) -> list[str]:
    return [r.content for r in mem.reflections(ReflectionKind.PREFERENCE)]


def test_durable_sentences_without_cue_words_are_kept(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Shellfish gives Nora hives.", T0)
    _said(mem, "Turn on the kitchen light.", T0 + 60)
    _said(mem, "Is the oven off?", T0 + 120)
    assert _rules(mem) == ["Shellfish gives Nora hives."]
    ctx = mem.context("Order dinner for Nora and me")
    assert "Shellfish gives Nora hives." in ctx.sections["constraints"].text


def test_an_aside_inside_a_request_is_read_on_its_own() -> None:
    assert split_clauses("Grab the bowl, and btw the blue one is mine. Thanks!") == [
        "Grab the bowl", "the blue one is mine."]


def test_a_revocation_retires_the_rule_and_keeps_what_holds_now(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Switch the porch light off every night at midnight.", T0)
    _said(mem, "We keep the kettle on the left counter.", T0 + 60)
    _said(mem, "Forget what I said about the porch light, leave it on.", T0 + 120)
    rules = _rules(mem)
    assert "Switch the porch light off every night at midnight." not in rules
    assert "Forget what I said about the porch light, leave it on." in rules
    assert "We keep the kettle on the left counter." in rules  # an unrelated rule stays
    ctx = mem.context("Is the porch light still on?")
    assert "midnight" not in ctx.text


def test_a_changed_rule_replaces_the_old_one_and_an_added_one_does_not(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "The green bags are for recycling.", T0)
    _said(mem, "We switched to the blue recycling bags.", T0 + 60)
    _said(mem, "Leo can't have gluten.", T0 + 120)
    _said(mem, "Leo can't have nuts either.", T0 + 180)
    rules = _rules(mem)
    assert "The green bags are for recycling." not in rules
    assert {"We switched to the blue recycling bags.", "Leo can't have gluten.", "Leo can't have nuts either."} <= set(rules)


def test_opposed_rules_of_two_people_are_shown_as_a_conflict(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "The hallway light stays on all night.", T0, speaker="anna")
    _said(mem, "The hallway light should not stay on all night.", T0 + 60, speaker="ben")
    ctx = mem.context("Set the lights for the night")
    conflicts = ctx.sections["conflicts"].text
    assert "stays on all night" in conflicts and "should not stay on" in conflicts
    assert "all still hold" not in ctx.text


def test_the_same_person_changing_their_mind_is_not_a_conflict() -> None:
    assert relation("Leave the porch light on at night.", "Never leave the porch light on at night.", 0.8) == "replaces"
    assert relation("Leave the porch light on at night.", "Never leave the porch light on at night.", 0.8,
                    same_speaker=False) == "conflicts"
    assert polarity("leave it on") == 1 and polarity("never leave it on") == -1


def test_revocation_subject_drops_the_revoking_words() -> None:
    assert revocation_subject("Forget what I said about the porch light, leave it on") == "the porch light, leave it on"
    assert revocation_subject("Never mind the thing about the blinds.") == "the blinds"


def test_one_lesson_per_failure(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    params = {"item_name": "mug", "source": "table", "target": "sink"}
    mem.record(UserRequest(text="Put the mug in the sink.", timestamp=T0))
    mem.record(SkillResultEvent(skill="pick_and_place", parameters=params, code="PREEMPTED",
                                message="the mug slipped", timestamp=T0 + 5))
    mem.close_segment("test")  # the result's segment closes before the engine's reflection arrives
    mem.record(Failure(what="the mug slipped out of the gripper", skill="pick_and_place", parameters=params,
                       root_cause="grasped by the rim", corrective_strategy="grasp the mug by the handle",
                       timestamp=T0 + 6))
    lessons = mem.reflections(ReflectionKind.FAILURE)
    assert len(lessons) == 1 and "by the handle" in lessons[0].content


def _episodes(mem: HierarchicalMemory) -> None:
    """One episode per note; the one about the cat is the oldest, and shares no word
    with the request, so only meaning brings it into a small budget."""
    notes = ["Kitty napped on the study armchair all afternoon."] + [
        f"{t} Entry {i}." for i in range(8) for t in ("The invoice scanner jammed on paper tray two.",
                                                       "Delivery van parked outside the loading bay at noon.")]
    for i, text in enumerate(notes):
        mem.record(Note(text=text, source="log", topic=f"t{i}", timestamp=T0 + 60 * i))
        mem.close_segment("test")


def test_episodes_are_ranked_by_meaning(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader, budget_tokens=400)
    _episodes(mem)
    mem.settle()
    ctx = mem.context("Where does the cat like to sleep?")
    assert "Kitty napped" in ctx.sections["episodes"].text


def test_old_episodes_quoting_a_revoked_rule_show_that_it_was_revoked() -> None:
    text = '[2026-03-02 07:00Z] topic — request: The green bags are for recycling. — evidence: "The green bags are for recycling."'
    out = redact_retired(text, ["The green bags are for recycling."])
    assert "green bags" not in out and "since revoked" in out and out.startswith("[2026-03-02 07:00Z] topic")


def test_without_meaning_memory_keeps_its_cue_words() -> None:
    mem = HierarchicalMemory(meaning=False)
    _said(mem, "I never drink coffee after lunch.", T0)
    _said(mem, "Shellfish gives Nora hives.", T0 + 60)
    mem.close_segment("test")
    assert _rules(mem) == ["I never drink coffee after lunch."]


def test_hashing_encoder_degrades_to_cue_words_with_a_warning(monkeypatch: pytest.MonkeyPatch,
                                                              caplog: pytest.LogCaptureFixture) -> None:
    from omniact_sdk.nlu.encoder import HashingEncoder

    with caplog.at_level(logging.WARNING, logger="omniact.memory"):
        mem = HierarchicalMemory(meaning=DurableReader(HashingEncoder()))
        _said(mem, "I never drink coffee after lunch.", T0)
    assert "cue words" in caplog.text
    assert _rules(mem) == ["I never drink coffee after lunch."]


def test_a_store_from_before_meaning_is_reindexed_on_open(tmp_path: Path, reader: DurableReader) -> None:
    path = tmp_path / "old.db"
    with HierarchicalMemory(SQLiteStore(path), meaning=False) as old:
        old.add_reflection("I never want music before 8 am.", category="hard_preference", timestamp=T0)
    with HierarchicalMemory(SQLiteStore(path), meaning=reader) as mem:
        _said(mem, "Forget what I said about the music before 8 am.", T0 + 60)
        assert _rules(mem) == []  # the old rule was found by meaning and retired


def test_the_shipped_reader_was_trained_on_the_current_dev_split() -> None:
    """Editing the labelled dev utterances without retraining would leave the
    shipped weights describing other data (retrain: scripts/train_durable_reader.py)."""
    import hashlib

    from omniact_sdk.memory.durable import FEATURE_NAMES, LABELS, load_weights

    dev = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "memory" / "extraction_dev.json"
    if not dev.exists():
        pytest.skip("not a source checkout")
    weights = load_weights()
    assert weights["trained_on"]["dev_sha256"] == hashlib.sha256(dev.read_bytes()).hexdigest()[:16]
    assert weights["labels"] == list(LABELS) and weights["features"] == list(FEATURE_NAMES)
    assert len(weights["W"]) == 384 + len(FEATURE_NAMES)


def test_episodes_of_a_reopened_store_are_ranked_by_meaning(tmp_path: Path, reader: DurableReader) -> None:
    path = tmp_path / "episodes.db"
    with HierarchicalMemory(SQLiteStore(path), meaning=False, budget_tokens=400) as old:
        _episodes(old)
    with HierarchicalMemory(SQLiteStore(path), meaning=reader, budget_tokens=400) as mem:
        mem.settle()
        assert "Kitty napped" in mem.context("Where does the cat like to sleep?").sections["episodes"].text


def test_a_curated_wording_is_not_redacted_after_a_restart(tmp_path: Path, reader: DurableReader) -> None:
    from omniact_sdk.memory.events import Preference

    path = tmp_path / "curated.db"
    with HierarchicalMemory(SQLiteStore(path), meaning=reader) as mem:
        _said(mem, "I'm vegetarian, no meat in any recipe you suggest.", T0)
        mem.record(Preference(content="vegetarian: no meat in any recipe", category="hard_preference",
                              timestamp=T0 + 5))
        assert _rules(mem) == ["vegetarian: no meat in any recipe"]
    with HierarchicalMemory(SQLiteStore(path), meaning=reader) as mem:
        assert "since revoked" not in mem.context("Suggest a recipe").text
