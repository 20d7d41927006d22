"""Whether a later sentence ends an earlier rule: one calibrated decision over
a pair, instead of a similarity threshold per case.

"We lost Grandad in March" ends "Grandad is strictly diabetic, no sweet
treats in his hampers"; "Nan's number changed" does not end "send Nan's
messages as voice notes", though both pairs share a person and are about as
similar (cosine 0.34 and 0.35). What tells them apart is several weak signals
together: whether the later sentence reports news (:mod:`.updates`), ends
something (a death, a move, a sale, a club that folded), names the same
person or thing, sets a different value, is closer to this rule than to the
others in force, or is only about today.

:class:`SupersedeReader` is a logistic regression over those signals
(:func:`pair_features`), trained by ``scripts/train_durable_reader.py --head
supersede`` on the dev split of ``benchmarks/data/memory/supersede_dev.json``
(never the held-out split). Memory asks it about every rule in force of the
same speaker when a person says something (``HierarchicalMemory``).
"""

from __future__ import annotations

import json
import re
from importlib import resources
from typing import Any, Optional, Sequence

from .durable import FEATURE_NAMES, form_features, retracts
from .meaning import has_change_word, polarity
from .retrieval import terms

__all__ = ["SupersedeReader", "PAIR_FEATURES", "pair_features", "candidate_rows", "train_pairs"]

# Something ended, left or is gone: the rules about it may no longer matter.
_ENDS = re.compile(
    r"\b(passed (?:away|on)|died|dead|we lost|lost (?:my|our|him|her)|funeral|moved (?:out|away|abroad|house|into|"
    r"in with|to)|went (?:to live|back)|lives with|rehomed|re-homed|new home|gave (?:away|up)|given up|sold|"
    r"got rid of|threw (?:out|away)|thrown out|donated|folded|closed|shut (?:down)?|ended|over now|is over|"
    r"are over|finished|broke|broken|fell (?:off|apart)|stopped working|packed in|cancel+ed|quit|left|retired|"
    r"outgrew|grown out of|grew out of|gone|split up|divorced|graduated|replaced|expired|no more|"
    r"won't be (?:coming|needing)|signed (?:me )?off|healed|recovered|deleted|done with|handed (?:\w+ )?back|"
    r"took (?:\w+ )?down|taken down|moved in|gave up|stopped)\b", re.I)
# A name (not at the start of the sentence): a person, a pet, a shop, a card.
_NAME = re.compile(r"(?<=[a-z,] )([A-Z][a-z]{2,})")
_NUMBER = re.compile(r"\b(\d+(?:[.,:]\d+)?|one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|"
                     r"fifteen|twenty|thirty|forty|fifty|sixty|hundred|half)\b", re.I)
# Only today: an exception, not a change of the rule ("keep the music going tonight").
_MOMENT = re.compile(r"\b(today|tonight|this (?:once|time|morning|afternoon|evening|weekend|week|"
                     r"(?:mon|tues|wednes|thurs|fri|satur|sun)day)|for (?:a|half an|an) (?:sec|second|minute|bit|"
                     r"hour|while)|for now|right now|at the moment|just now|skip (?:this|the next))\b", re.I)
# A new one of something takes the old one's place, and its rules with it ("a new carer", "same number").
_NEW_THING = re.compile(r"\b(new|another|more|extra|a second)\b", re.I)
_SAME_THING = re.compile(r"\b(same|still|as usual|the usual)\b", re.I)
# Words that tell nothing about which rule is meant ("keep", "always", "house").
_GENERIC = frozenset("""keep always never every thing things stuff time day days night put use want like love
house home room place way lot bit really please someone anyone""".split())

PAIR_FEATURES = ("bias", "cosine", "clause_cosine", "update", "change_word", "retracts", "new_is_rule",
                 "shared_words", "ends", "ends_shared", "new_value", "opposed", "old_is_constraint",
                 "question", "momentary", "best_match", "margin", "new_thing", "same_thing", "habitual",
                 "imperative", "shared_name")


def _numbers(text: str) -> set[str]:
    return {m.lower() for m in _NUMBER.findall(text)}


def pair_features(new_text: str, old_text: str, *, cosine: float, clause_cosine: float, update: float,
                  new_is_rule: bool, old_is_constraint: bool, best_match: bool, margin: float) -> list[float]:
    """The signals of one (later sentence, earlier rule) pair, in :data:`PAIR_FEATURES` order.

    ``cosine``: of the two sentences; ``clause_cosine``: the best of the later
    sentence's clauses against the rule; ``update``: the update reader's
    probability for the later sentence; ``best_match`` and ``margin``: whether
    this rule is the closest of those in force to the later sentence, and by
    how much (negative: how far behind the closest)."""
    shared = {w for w in terms(new_text) & terms(old_text) if w not in _GENERIC and not w.isdigit()}
    form = dict(zip(FEATURE_NAMES, form_features(new_text)))
    names = {w.lower() for w in _NAME.findall(new_text)} & {w.lower() for w in _NAME.findall(old_text)}
    ends = bool(_ENDS.search(new_text))
    new_nums, old_nums = _numbers(new_text), _numbers(old_text)
    return [
        1.0,
        cosine,
        max(cosine, clause_cosine),
        update,
        float(has_change_word(new_text)),
        float(retracts(new_text)),
        float(new_is_rule),
        min(len(shared), 3) / 3.0,
        float(ends),
        float(ends and bool(shared)),
        float(bool(new_nums) and bool(old_nums) and new_nums != old_nums),
        float(polarity(new_text) != polarity(old_text)),
        float(old_is_constraint),
        float(form["question"] > 0 or "?" in new_text),
        float(bool(_MOMENT.search(new_text))),
        float(best_match),
        margin,
        float(bool(_NEW_THING.search(new_text))),
        float(bool(_SAME_THING.search(new_text))),
        form["habitual"],
        form["imperative"],
        float(bool(names)),
    ]


def candidate_rows(new_text: str, vectors: Sequence[Any], *, update: float, new_is_rule: bool,
                   candidates: Sequence[tuple[str, Any, bool]]) -> list[list[float]]:
    """:func:`pair_features` of a later utterance against each candidate rule.

    ``vectors``: the utterance's embedding first, then its sentences' and
    clauses'; ``candidates``: (text, vector, is_constraint) of the rules in
    force (a candidate without a vector scores 0 similarity)."""
    if not candidates:
        return []
    sims: list[tuple[float, float]] = []
    for _, vec, _ in candidates:
        if vec is None or vectors[0] is None:
            sims.append((0.0, 0.0))
            continue
        whole = float(vectors[0] @ vec)
        sims.append((whole, max([whole] + [float(v @ vec) for v in vectors[1:]])))
    best = [c for _, c in sims]
    top = max(best)
    second = sorted(best, reverse=True)[1] if len(best) > 1 else 0.0
    rows = []
    for (text, _, constraint), (whole, clause) in zip(candidates, sims):
        is_best = clause >= top
        margin = clause - second if is_best else clause - top
        rows.append(pair_features(new_text, text, cosine=whole, clause_cosine=clause, update=update,
                                  new_is_rule=new_is_rule, old_is_constraint=constraint,
                                  best_match=is_best and len(candidates) > 1 or len(candidates) == 1,
                                  margin=margin))
    return rows


class SupersedeReader:
    """``probability(features)``: how likely a later sentence ends an earlier rule.

    :param weights: a dict with ``w`` (one per :data:`PAIR_FEATURES`) and
        ``threshold`` (default: the shipped ``data/supersede_reader.json``)
    """

    def __init__(self, *, weights: Optional[dict[str, Any]] = None, threshold: Optional[float] = None) -> None:
        data = weights or json.loads(resources.files("omniact_sdk.memory")
                                     .joinpath("data/supersede_reader.json").read_text(encoding="utf-8"))
        if list(data.get("features", ())) != list(PAIR_FEATURES):
            raise ValueError("supersede reader weights are for other features; retrain them "
                             "(scripts/train_durable_reader.py --head supersede)")
        self.encoder_name = data.get("encoder")
        self.w = [float(x) for x in data["w"]]
        self.threshold = float(threshold if threshold is not None else data.get("threshold", 0.5))

    def probability(self, features: Sequence[float]) -> float:
        import math

        z = sum(a * b for a, b in zip(self.w, features))
        return 1.0 / (1.0 + math.exp(-max(-30.0, min(30.0, z))))

    def ends(self, features: Sequence[float]) -> bool:
        return self.probability(features) >= self.threshold


def train_pairs(x: Sequence[Sequence[float]], y: Sequence[int], *, l2: float = 1e-2, steps: int = 6000,
                lr: float = 0.1) -> list[float]:
    """Logistic regression by full-batch gradient descent, classes balanced;
    deterministic. Returns the weights (the bias is feature 0, not regularised)."""
    import numpy as np

    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    pos = max(1.0, ya.sum())
    neg = max(1.0, len(ya) - ya.sum())
    sw = np.where(ya > 0, len(ya) / (2 * pos), len(ya) / (2 * neg))
    w = np.zeros(xa.shape[1])
    reg = np.full(xa.shape[1], l2)
    reg[0] = 0.0
    for _ in range(steps):
        p = 1.0 / (1.0 + np.exp(-(xa @ w)))
        g = xa.T @ ((p - ya) * sw) / len(ya) + reg * w
        w -= lr * g * 10
    return [round(float(v), 5) for v in w]
