"""Which earlier rules a later sentence ends, decided per pair by the supersede
reader (omniact_sdk/memory/supersede.py)."""

from __future__ import annotations

import hashlib
import json
import logging
from importlib import resources
from pathlib import Path

import pytest

pytest.importorskip("numpy")

from omniact_sdk.memory import HierarchicalMemory  # noqa: E402
from omniact_sdk.memory.durable import DurableReader  # noqa: E402
from omniact_sdk.memory.events import UserRequest  # noqa: E402
from omniact_sdk.memory.records import ReflectionKind  # noqa: E402
from omniact_sdk.memory.supersede import PAIR_FEATURES, SupersedeReader, pair_features, train_pairs  # noqa: E402

T0 = 1_790_000_000.0


def _said(mem: HierarchicalMemory, *texts: str, speaker: str = "user") -> None:
    for i, text in enumerate(texts):
        mem.record(UserRequest(text=text, timestamp=T0 + 86400 * i, speaker=speaker))


def _rules(mem: HierarchicalMemory) -> list[str]:
    return [r.content for r in mem.reflections(ReflectionKind.PREFERENCE)]


def _judge_of(feature: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A reader that ends a rule exactly when ``feature`` is on: the mechanism, not the weights."""
    import omniact_sdk.memory.hierarchical as hier

    w = [0.0] * len(PAIR_FEATURES)
    w[0] = -5.0
    w[PAIR_FEATURES.index(feature)] = 10.0
    judge = SupersedeReader(weights={"features": list(PAIR_FEATURES), "w": w, "threshold": 0.5,
                                     "encoder": "all-MiniLM-L6-v2"})
    monkeypatch.setattr(hier, "SupersedeReader", lambda: judge)


def test_features_name_what_they_measure() -> None:
    row = pair_features("We lost Grandad in March.", "Grandad is strictly diabetic, no sweet treats.",
                        cosine=0.34, clause_cosine=0.34, update=0.9, new_is_rule=False, old_is_constraint=True,
                        best_match=True, margin=0.2)
    got = dict(zip(PAIR_FEATURES, row))
    assert len(row) == len(PAIR_FEATURES)
    assert got["ends"] == 1.0 and got["ends_shared"] == 1.0 and got["shared_words"] > 0
    assert got["old_is_constraint"] == 1.0 and got["momentary"] == 0.0
    row = pair_features("Keep the music going tonight, it's Sarah's leaving do.", "Music off at 11 on weeknights.",
                        cosine=0.6, clause_cosine=0.6, update=0.8, new_is_rule=False, old_is_constraint=False,
                        best_match=True, margin=0.2)
    assert dict(zip(PAIR_FEATURES, row))["momentary"] == 1.0
    row = pair_features("Bedroom at 23 overnight is plenty.", "Keep the bedroom at 20 at night.",
                        cosine=0.7, clause_cosine=0.7, update=0.1, new_is_rule=True, old_is_constraint=False,
                        best_match=True, margin=0.3)
    assert dict(zip(PAIR_FEATURES, row))["new_value"] == 1.0


def test_a_rule_the_reader_says_is_ended_is_retired_and_redacted(reader: DurableReader,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    _judge_of("ends_shared", monkeypatch)
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Grandad is strictly diabetic, no sweet treats in his hampers.",
          "Aunt Rosa loves anything with marzipan.", "We lost Grandad in March.")
    rules = _rules(mem)
    assert "Grandad is strictly diabetic, no sweet treats in his hampers." not in rules
    assert "Aunt Rosa loves anything with marzipan." in rules  # nothing of hers ended
    assert "strictly diabetic" not in mem.context("Pick Christmas hampers for the family.").text


def test_another_persons_rule_is_never_ended(reader: DurableReader, monkeypatch: pytest.MonkeyPatch) -> None:
    _judge_of("ends_shared", monkeypatch)
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Grandad is strictly diabetic, no sweet treats in his hampers.", speaker="mum")
    _said(mem, "We lost Grandad in March.", speaker="sam")
    assert "Grandad is strictly diabetic, no sweet treats in his hampers." in _rules(mem)


def test_a_wish_ends_no_health_rule(reader: DurableReader, monkeypatch: pytest.MonkeyPatch) -> None:
    _judge_of("shared_words", monkeypatch)  # the reader would end it: the guard keeps it
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Dad is diabetic, no sugary snacks for him.", "Dad would love some chocolate cake.")
    assert "Dad is diabetic, no sugary snacks for him." in _rules(mem)


def test_the_shipped_weights_end_news_and_keep_neighbours(reader: DurableReader) -> None:
    mem = HierarchicalMemory(meaning=reader)
    _said(mem, "Keep my Thursday evenings free for choir.", "Lunch meetings are best at half twelve.",
          "Choir folded over the summer, not enough tenors.")
    rules = _rules(mem)
    assert "Keep my Thursday evenings free for choir." not in rules
    assert "Lunch meetings are best at half twelve." in rules


def test_missing_supersede_weights_degrade_to_similarity(reader: DurableReader, monkeypatch: pytest.MonkeyPatch,
                                                         caplog: pytest.LogCaptureFixture) -> None:
    import omniact_sdk.memory.hierarchical as hier

    def missing(*a, **k):
        raise OSError("no data/supersede_reader.json")

    monkeypatch.setattr(hier, "SupersedeReader", missing)
    mem = HierarchicalMemory(meaning=reader)
    with caplog.at_level(logging.WARNING, logger="omniact.memory"):
        _said(mem, "Never put the knives in the dishwasher, they go blunt.",
              "We bought dishwasher-safe knives, in they go with everything else.")
    assert "no supersede reader" in caplog.text
    assert "Never put the knives in the dishwasher, they go blunt." not in _rules(mem)  # the old thresholds


def test_weights_for_other_features_are_refused() -> None:
    with pytest.raises(ValueError, match="other features"):
        SupersedeReader(weights={"features": ["bias"], "w": [0.0]})


def test_training_separates_a_clean_signal() -> None:
    x = [[1.0, float(i % 2)] for i in range(40)]
    y = [i % 2 for i in range(40)]
    w = train_pairs(x, y, l2=1e-3)
    assert w[1] > 2.0 and w[0] < 0


def test_the_shipped_reader_was_trained_on_the_current_dev_pairs() -> None:
    """Editing supersede_dev.json without retraining would leave the weights describing
    other data (retrain: scripts/train_durable_reader.py --head supersede)."""
    dev = Path(__file__).resolve().parents[2] / "benchmarks" / "data" / "memory" / "supersede_dev.json"
    if not dev.exists():
        pytest.skip("not a source checkout")
    weights = json.loads(resources.files("omniact_sdk.memory").joinpath("data/supersede_reader.json").read_text())
    assert weights["trained_on"]["dev_sha256"] == hashlib.sha256(dev.read_bytes()).hexdigest()[:16]
    assert weights["features"] == list(PAIR_FEATURES)


def test_the_supersede_benchmark_scores_stale_and_wrongly_retired() -> None:
    bench = pytest.importorskip("omniact_bench.benchmarks.memory_supersede",
                                reason="the bench plugin is not installed")
    items = [{"id": "a", "said": ["x", "y", "z"], "then": "t", "retires": [0]},
             {"id": "b", "said": ["x", "y"], "then": "t", "retires": [1]}]
    results = [{"id": "a", "kept": [True, True, False], "before": [True, True, False],
                "after": [True, False, False], "retires": [0]},
               {"id": "b", "kept": [True, True], "before": [True, True], "after": [True, False], "retires": [1]},
               {"id": "c", "kept": [True, True], "before": [False, True], "after": [False, True], "retires": []}]
    items.append({"id": "c", "said": ["x", "y"], "then": "t", "retires": []})
    out = bench.score(results, items)
    assert (out["to_retire"], out["stale"]) == (2, 1)        # a kept its retired rule: stale
    assert (out["to_keep"], out["wrongly_retired"]) == (4, 2)  # a lost "y"; c's "y" retired its "x"
    assert out["retired_before_the_later_sentence"] == 1
    assert out["unscored_sentences"] == 1 and out["items_right"] == 1  # a's "z" was never shown
    assert [e["id"] for e in out["errors"]] == ["a", "c"]


def test_the_supersede_benchmark_runs_an_item_through_memory(reader: DurableReader) -> None:
    bench = pytest.importorskip("omniact_bench.benchmarks.memory_supersede",
                                reason="the bench plugin is not installed")
    got = bench.run_item({"id": "a", "said": ["Keep my Thursday evenings free for choir.",
                                              "Lunch meetings are best at half twelve."],
                          "then": "Choir folded over the summer, not enough tenors.", "retires": [0]})
    assert got["kept"] == got["before"] == [True, True] and got["after"] == [False, True]
