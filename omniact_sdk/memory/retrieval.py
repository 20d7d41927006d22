"""Lexical relevance for retrieval: content words with light stemming and
an IDF-weighted overlap score. No model files; fast enough for thousands of
items per call."""

from __future__ import annotations

import math
import re
from collections import Counter
from typing import Iterable

__all__ = ["LexicalIndex", "terms"]

_WORD = re.compile(r"[a-z0-9]+")
_STOP = frozenset("""
a about above after again all also am an and any are as at be because been before being below
between both but by can could did do does doing down during each few for from further had has have
having he her here hers him his how i if in into is it its itself just me more most my myself no nor
not now of off on once only or other our ours out over own please same she should so some such than
that the their them then there these they this those through to too under until up very was we were
what when where which while who whom why will with would you your yours yourself let lets make get
go going want need like one two also ok okay sure thanks thank hey hi hello tell say said
""".split())


def _stem(word: str) -> str:
    for suffix in ("ing", "ies", "ed", "es", "s"):
        if len(word) > len(suffix) + 3 and word.endswith(suffix):
            return word[: -len(suffix)] + ("y" if suffix == "ies" else "")
    return word


def terms(text: str) -> frozenset[str]:
    """Content words of ``text`` (lower case, stop words dropped, stemmed)."""
    return frozenset(_stem(w) for w in _WORD.findall(text.lower()) if w not in _STOP and len(w) > 1)


class LexicalIndex:
    """Document frequencies over everything retrievable, updated incrementally."""

    def __init__(self) -> None:
        self._df: Counter[str] = Counter()
        self._n = 0

    def add(self, doc_terms: Iterable[str]) -> None:
        self._df.update(set(doc_terms))
        self._n += 1

    def idf(self, term: str) -> float:
        return math.log(1.0 + (self._n + 1) / (self._df.get(term, 0) + 1))

    def score(self, query: frozenset[str], doc: frozenset[str]) -> float:
        """Sum of IDF over shared terms, damped by document length."""
        if not query or not doc:
            return 0.0
        shared = query & doc
        if not shared:
            return 0.0
        return sum(self.idf(t) for t in shared) / math.sqrt(1.0 + len(doc) / 16.0)
