"""The NumPy MiniLM encoder gives the reference model's embeddings; the
fallback works without it."""

from __future__ import annotations

import logging

import pytest

from omniact_sdk.nlu import encoder as enc

np = pytest.importorskip("numpy")


@pytest.fixture(scope="module")
def minilm() -> enc.MiniLMEncoder:
    try:
        return enc.MiniLMEncoder()
    except enc.ModelMissing as exc:
        pytest.skip(str(exc))


def test_matches_the_sentence_transformers_reference(minilm: enc.MiniLMEncoder) -> None:
    # The sentence-transformers documentation's example pairs for all-MiniLM-L6-v2.
    v = minilm.encode(["The new movie is awesome", "The new movie is so great",
                       "The cat sits outside", "The cat plays in the garden"])
    assert v.shape == (4, 384)
    assert float(v[0] @ v[1]) == pytest.approx(0.8939, abs=2e-4)
    assert float(v[2] @ v[3]) == pytest.approx(0.6788, abs=2e-4)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-5)


def test_batched_and_single_forward_agree(minilm: enc.MiniLMEncoder) -> None:
    texts = ["turn on the light", "go to the kitchen and check whether the cup is there", "hi"]
    batched = minilm._encode_many(texts)
    for text, vec in zip(texts, batched):
        assert np.allclose(vec, minilm._encode_one(text), atol=1e-5)


def test_meaning_not_spelling(minilm: enc.MiniLMEncoder) -> None:
    couch, sofa, coffee = minilm.encode(["couch", "sofa", "coffee table"])
    assert float(couch @ sofa) > float(couch @ coffee) + 0.2


def test_dictionary_tells_words_from_typos(minilm: enc.MiniLMEncoder) -> None:
    words = minilm.words()
    assert {"whole", "ready", "weather"} <= words
    assert "wether" not in words and "trun" not in words


def test_hashing_fallback_needs_no_model() -> None:
    h = enc.HashingEncoder()
    a, b, c = h.encode(["turn on the light", "turn the light on", "what is the weather"])
    assert float(a @ b) > float(a @ c)
    assert h.encode([""]).shape == (1, h.dim)


def test_missing_model_degrades_with_a_warning(monkeypatch: pytest.MonkeyPatch,
                                               caplog: pytest.LogCaptureFixture) -> None:
    def missing() -> str:
        raise enc.ModelMissing("not installed")

    monkeypatch.setattr(enc, "_model_zip", missing)
    monkeypatch.setattr(enc, "_DEFAULT", None)
    monkeypatch.delenv("OMNIACT_ENCODER", raising=False)
    with caplog.at_level(logging.WARNING, logger="omniact.nlu"):
        got = enc.default_encoder()
    assert isinstance(got, enc.HashingEncoder)
    assert "without a sentence-embedding model" in caplog.text
