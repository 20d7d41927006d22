"""Meaning for memory: which rule a new one replaces, and which stored items
a request is about (which sentences are durable: :mod:`.durable`).

The planner's sentence-embedding model (:mod:`omniact_sdk.nlu.encoder`) is
shared, so a request is embedded once for both.

- :func:`relation` decides whether a new rule restates, replaces, conflicts
  with or adds to an older one.
- :class:`VectorIndex` embeds stored items off the critical path (a worker
  thread), so recording stays fast; an item not embedded yet is ranked by
  its words alone until it is.
"""

from __future__ import annotations

import logging
import queue
import re
import threading
from typing import TYPE_CHECKING, Any, Optional, Sequence

if TYPE_CHECKING:
    from ..nlu.encoder import SentenceEncoder

log = logging.getLogger("omniact.memory")

__all__ = ["VectorIndex", "relation", "polarity", "revocation_subject", "has_replacement", "best_matches"]

# -- how a new rule relates to an older one ---------------------------------
_CHANGE = re.compile(r"\b(switched|switch(?:ing)? to|changed|now|nowadays|these days|anymore|any more|no longer|"
                     r"instead|moved|new|back to|from now on|actually|turns out|started|stopped|"
                     r"reorgani[sz]ed|rearranged|replaced|got rid of|change of plans?|on second thought|move (?:it|the \w+) to)\b",
                     re.I)
_ADDS = re.compile(r"\b(also|too|as well|either|another|in addition|besides)\b", re.I)
_NEG = re.compile(r"\b(no|not|never|don't|dont|can't|cant|cannot|won't|shouldn't|mustn't|without|off|stop|avoid|"
                  r"isn't|aren't|nothing|none)\b|n't\b", re.I)


def has_change_word(text: str) -> bool:
    """ "switched", "now", "no longer", "instead": the sentence says something changed."""
    return bool(_CHANGE.search(text))


def polarity(text: str) -> int:
    """+1 or -1 by the parity of negations: "leave it on" vs "never leave it on"."""
    return -1 if len(_NEG.findall(text)) % 2 else 1


# Similarities of all-MiniLM-L6-v2 (cosine), set on the dev split.
SAME = 0.86      # a restatement: the newer wording replaces the older
CHANGED = 0.45   # with a change word ("switched", "now", "no longer"): a replacement
OPPOSED = 0.75   # opposite polarity on the same subject: later replaces, or a conflict
REVOKES = 0.30   # a revocation retires the closest rule above this
REVOKES_UNCUED = 0.50  # ... or above this when no word in it retracts anything


def relation(new_text: str, old_text: str, similarity: float, *, same_speaker: bool = True,
             same_family: bool = True) -> str:
    """``"replaces"``, ``"conflicts"`` or ``"adds"``: how a new durable sentence
    stands to an older active one of the given similarity.

    ``same_family``: both are constraints (health, safety, prohibitions), or both
    are not. Only a constraint replaces a constraint: a later craving ("I'd love
    something flavored now") does not lift "no sugar, I'm diabetic"; set against
    it, they are shown as a conflict to ask about."""
    opposed = polarity(new_text) != polarity(old_text)
    if similarity >= OPPOSED and opposed and not _CHANGE.search(new_text):
        return "replaces" if same_speaker and same_family else "conflicts"
    if similarity >= SAME:
        return "replaces" if same_family else "adds"
    if _ADDS.search(new_text):
        return "adds"
    if _CHANGE.search(new_text) and similarity >= CHANGED and same_family:
        return "replaces"
    return "adds"


_REVOKE_HEAD = re.compile(r"^\s*(?:(?:oh|ok|okay|actually|and|so|hey)[, ]+)*(?:please\s+)?"
                          r"(?:forget|never ?mind|scratch|ignore|disregard|cancel|undo|drop|strike|"
                          r"remove|i take back)\b(?:\s+(?:what i (?:said|told you)|the (?:thing|rule|note|bit|"
                          r"instruction|stuff)|my earlier \w+))?(?:\s+(?:about|on|regarding))?\s*", re.I)


def revocation_subject(text: str) -> str:
    """What a revocation is about: "forget what I said about the porch light" -> "the porch light"."""
    return _REVOKE_HEAD.sub("", text).strip(" ,.") or text


def has_replacement(text: str) -> bool:
    """A revocation that also says what holds now ("..., leave it on")."""
    rest = _REVOKE_HEAD.sub("", text)
    return rest != text and ("," in rest or " and " in rest.lower() or bool(re.search(
        r"\b(again|now|instead|fine|okay|ok|can|leave|keep)\b", rest, re.I)))


# -- embeddings of stored items, off the critical path -------------------------
class VectorIndex:
    """Vectors of stored items by reference, computed by a worker thread.

    ``submit`` never blocks on the model; ``vector`` returns None until the
    item is embedded; ``settle`` waits for the queue (tests, benchmarks between
    rounds, shutdown).
    """

    def __init__(self, encoder: Optional["SentenceEncoder"], *, max_chars: int = 240) -> None:
        self.encoder = encoder
        self.max_chars = max_chars
        self._vectors: dict[str, Any] = {}
        self._queue: "queue.Queue[tuple[str, str]]" = queue.Queue()
        self._thread: Optional[threading.Thread] = None
        self._lock = threading.Lock()
        self.enabled = encoder is not None

    def put(self, ref: str, vector: Any) -> None:
        self._vectors[ref] = vector

    def submit(self, ref: str, text: str) -> None:
        if not self.enabled or ref in self._vectors:
            return
        with self._lock:
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=self._work, name="omniact-memory-index", daemon=True)
                self._thread.start()
        self._queue.put((ref, text[: self.max_chars]))

    def vector(self, ref: str) -> Any:
        return self._vectors.get(ref)

    def embed(self, text: str) -> Any:
        """One text now (the request: the encoder's cache shares it with the planner)."""
        if not self.enabled or not text.strip():
            return None
        assert self.encoder is not None
        return self.encoder.encode([text[: self.max_chars]])[0]

    def settle(self, timeout: Optional[float] = None) -> None:
        if self._thread is not None and self._thread.is_alive():
            self._queue.join() if timeout is None else _join(self._queue, timeout)

    def _work(self) -> None:
        while True:
            batch = [self._queue.get()]
            while len(batch) < 32:
                try:
                    batch.append(self._queue.get_nowait())
                except queue.Empty:
                    break
            try:
                if self.encoder is not None:
                    vecs = self.encoder.encode([t for _, t in batch])
                    for (ref, _), v in zip(batch, vecs):
                        self._vectors[ref] = v
            except Exception:  # an index is a ranking aid: never take memory down
                log.warning("memory: embedding stored items failed; ranking by words", exc_info=True)
            finally:
                for _ in batch:
                    self._queue.task_done()


def _join(q: "queue.Queue[Any]", timeout: float) -> None:
    import time

    end = time.monotonic() + timeout
    while q.unfinished_tasks and time.monotonic() < end:
        time.sleep(0.005)


def cosine(a: Any, b: Any) -> float:
    if a is None or b is None:
        return 0.0
    return float(a @ b)


def best_matches(vec: Any, candidates: Sequence[tuple[int, Any]]) -> list[tuple[float, int]]:
    """(similarity, id) of candidates with vectors, best first."""
    out = [(cosine(vec, v), i) for i, v in candidates if v is not None]
    out.sort(reverse=True)
    return out
