"""Which sentences report that something changed, so that an older rule on the
same subject may no longer hold.

People rarely revoke a rule by naming it. They tell the news: "we bought
dishwasher-safe knives", "Grandma moved into the care home", "choir folded
over the summer". None of these has a word that retracts anything, and most
are not rules themselves. :class:`UpdateReader` is a two-class softmax
(``update`` / ``stable``) over the shared sentence embedding and the durable
reader's form features, trained by ``scripts/train_durable_reader.py --head
update`` on ``data/update_exemplars.json`` (sentences written for it, none from
a benchmark case set). Memory retires the rule in force that such a sentence is
most about (:data:`UPDATE_TOPIC` similarity or more, see
``HierarchicalMemory``).
"""

from __future__ import annotations

import json
from importlib import resources
from typing import TYPE_CHECKING, Any, Optional, Sequence

from .durable import form_features

if TYPE_CHECKING:
    from ..nlu.encoder import SentenceEncoder

__all__ = ["UpdateReader", "UPDATE_LABELS", "UPDATE_TOPIC", "load_update_exemplars"]

UPDATE_LABELS = ("update", "stable")
# Cosine similarity (all-MiniLM-L6-v2) between a news sentence, or one of its
# clauses, and the rule it changes: set on the dev splits of the everyday sets.
UPDATE_TOPIC = 0.40


class UpdateReader:
    """``probability(vectors, texts)``: how likely each sentence reports a change.

    :param weights: a weights dict as :func:`omniact_sdk.memory.durable.train`
        returns with ``labels=UPDATE_LABELS`` (default: the shipped file)
    :param threshold: the least probability of ``update`` that counts (default:
        the shipped file's)
    """

    def __init__(self, *, weights: Optional[dict[str, Any]] = None, threshold: Optional[float] = None) -> None:
        data = weights or json.loads(resources.files("omniact_sdk.memory")
                                     .joinpath("data/update_reader.json").read_text(encoding="utf-8"))
        if tuple(data.get("labels", ())) != UPDATE_LABELS:
            raise ValueError(f"update reader weights have labels {data.get('labels')!r}, not {UPDATE_LABELS!r}")
        self.encoder_name = data.get("encoder")
        self._data = data
        self._w: Any = None
        self._b: Any = None
        self.threshold = float(threshold if threshold is not None else data.get("threshold", 0.5))

    def probability(self, vectors: Any, texts: Sequence[str]) -> list[float]:
        """P(update) of each text, from its embedding (computed by the caller, shared)."""
        import numpy as np

        if self._w is None:
            self._w = np.asarray(self._data["W"], dtype=np.float32)
            self._b = np.asarray(self._data["b"], dtype=np.float32)
        x = np.hstack([np.asarray(vectors, dtype=np.float32).reshape(len(texts), -1),
                       np.asarray([form_features(t) for t in texts], dtype=np.float32)])
        z = x @ self._w + self._b
        z = np.exp(z - z.max(1, keepdims=True))
        return (z / z.sum(1, keepdims=True))[:, 0].astype(float).tolist()

    def is_update(self, vector: Any, text: str) -> bool:
        return self.probability([vector], [text])[0] >= self.threshold


def load_update_exemplars() -> list[tuple[str, str]]:
    data = json.loads(resources.files("omniact_sdk.memory").joinpath("data/update_exemplars.json")
                      .read_text(encoding="utf-8"))
    return [(t, label) for label in UPDATE_LABELS for t in data.get(label, [])]


def train_update_reader(encoder: "SentenceEncoder", items: Sequence[tuple[str, str]], **kw: Any) -> dict[str, Any]:
    from .durable import train

    return train(encoder, items, labels=UPDATE_LABELS, fmt="omniact-update-reader/1", **kw)
