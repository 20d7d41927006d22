"""News that changes a rule: "we bought dishwasher-safe knives" retires "never put the
knives in the dishwasher", with no word that retracts anything."""

from __future__ import annotations

import json
import logging

import pytest

pytest.importorskip("numpy")

from omniact_sdk.memory import HierarchicalMemory  # noqa: E402
from omniact_sdk.memory.durable import DurableReader  # noqa: E402
from omniact_sdk.memory.events import UserRequest  # noqa: E402
from omniact_sdk.memory.records import ReflectionKind  # noqa: E402
from omniact_sdk.memory.updates import UPDATE_LABELS, UpdateReader, load_update_exemplars  # noqa: E402

T0 = 1_790_000_000.0


def _said(mem: HierarchicalMemory, *texts: str) -> None:
    for i, text in enumerate(texts):
        mem.record(UserRequest(text=text, timestamp=T0 + 600 * i))


def _rules(mem: HierarchicalMemory) -> list[str]:
    return [r.content for r in mem.reflections(ReflectionKind.PREFERENCE)]


def test_news_retires_the_rule_it_is_about(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Never put the cast iron pan in the dishwasher, it rusts.",
          "The spare bulbs are in the hall cupboard.",
          "We got the pan enamelled, it's fine in the dishwasher now.")
    rules = _rules(mem)
    assert "Never put the cast iron pan in the dishwasher, it rusts." not in rules
    assert "The spare bulbs are in the hall cupboard." in rules  # unrelated: stays
    ctx = mem.context("Load the dishwasher")
    assert "it rusts" not in ctx.text  # neither as a rule nor quoted in an old episode


def test_news_that_is_no_rule_itself_stands_where_the_rule_stood(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Keep Wednesday evenings free, I have pottery class.",
          "The pottery studio shut down for good.")
    rules = _rules(mem)
    assert "Keep Wednesday evenings free, I have pottery class." not in rules
    replaced = [r for r in mem.reflections(ReflectionKind.PREFERENCE) if r.data.get("replaces")]
    assert [r.content for r in replaced] == ["The pottery studio shut down for good."]


def test_a_one_off_event_about_the_same_thing_changes_no_rule(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Tulips are toxic to the cat, keep them out of the house.",
          "My neighbour brought round a bunch of tulips this afternoon.")
    assert "Tulips are toxic to the cat, keep them out of the house." in _rules(mem)


def test_a_craving_lifts_no_health_rule(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Dad is diabetic, no sugary snacks for him.", "Dad would love some chocolate now.")
    assert "Dad is diabetic, no sugary snacks for him." in _rules(mem)


def test_the_shipped_update_reader_matches_its_exemplars() -> None:
    items = load_update_exemplars()
    assert {label for _, label in items} == set(UPDATE_LABELS)
    from importlib import resources

    weights = json.loads(resources.files("omniact_sdk.memory").joinpath("data/update_reader.json").read_text())
    assert weights["trained_on"]["exemplars"] == len(items), "retrain: scripts/train_durable_reader.py --head update"


def test_update_weights_of_another_shape_are_refused() -> None:
    with pytest.raises(ValueError, match="labels"):
        UpdateReader(weights={"labels": ["a", "b", "c"], "W": [], "b": []})


def test_missing_update_weights_degrade_to_change_words(reader: DurableReader, monkeypatch: pytest.MonkeyPatch,
                                                        caplog: pytest.LogCaptureFixture) -> None:
    import omniact_sdk.memory.hierarchical as hier

    def missing(*a, **k):
        raise OSError("no data/update_reader.json")

    monkeypatch.setattr(hier, "UpdateReader", missing)
    mem = HierarchicalMemory(meaning=reader)
    with caplog.at_level(logging.WARNING, logger="omniact.memory"):
        _said(mem, "The green bags are for recycling.", "We switched to the blue recycling bags.")
    assert "no update reader" in caplog.text
    assert _rules(mem) == ["We switched to the blue recycling bags."]


def test_update_weights_for_another_encoder_degrade_to_change_words(reader: DurableReader,
                                                                    monkeypatch: pytest.MonkeyPatch,
                                                                    caplog: pytest.LogCaptureFixture) -> None:
    import omniact_sdk.memory.hierarchical as hier

    real = hier.UpdateReader

    def other_encoder():
        r = real()
        r.encoder_name = "some-other-model"
        return r

    def no_supersede_weights():
        raise OSError("no data/supersede_reader.json")

    monkeypatch.setattr(hier, "UpdateReader", other_encoder)
    # The supersede reader would still end the rule ("shut down"): this is the change words alone.
    monkeypatch.setattr(hier, "SupersedeReader", no_supersede_weights)
    mem = HierarchicalMemory(meaning=reader)
    with caplog.at_level(logging.WARNING, logger="omniact.memory"):
        _said(mem, "Keep Wednesday evenings free, I have pottery class.", "The pottery studio shut down for good.")
    assert "some-other-model" in caplog.text
    assert "Keep Wednesday evenings free, I have pottery class." in _rules(mem)  # no change word: nothing retired


def test_the_extraction_benchmark_scores_the_update_reader(reader: DurableReader) -> None:
    evaluate_updates = pytest.importorskip("omniact_bench.benchmarks.memory_extraction",
                                           reason="the bench plugin is not installed").evaluate_updates

    items = [{"text": "The swimming pool shut down in the spring.", "label": "update"},
             {"text": "We switched to the green bin for glass.", "label": "update"},
             {"text": "Pass me the salt.", "label": "stable"}]
    out = evaluate_updates(items, reader.encoder)
    assert out["items"] == 3 and out["updates"] == 2
    assert out["change_words"] == {"precision": 1.0, "recall": 0.5}  # "switched" only
    assert 0.0 <= out["reader"]["precision"] <= 1.0 and 0.0 <= out["reader"]["recall"] <= 1.0
