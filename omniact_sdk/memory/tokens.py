"""Token counting: an interface and a model-free default estimator.

The planner's budget is in model tokens, but the SDK cannot ship every
model's tokenizer. :class:`EstimatingTokenCounter` approximates BPE counts
(cl100k-like) from words, digit groups and punctuation; docs/memory.md gives
its measured error. Plug a real tokenizer in with :class:`CallableTokenCounter`.
"""

from __future__ import annotations

import re
from typing import Callable, Protocol, runtime_checkable

__all__ = ["CallableTokenCounter", "EstimatingTokenCounter", "TokenCounter", "default_counter"]


@runtime_checkable
class TokenCounter(Protocol):
    """Counts the tokens a model would see for ``text``."""

    #: Stable identifier; cached counts are redone when it changes.
    name: str

    def count(self, text: str) -> int: ...


# Letters, digit runs and single non-space symbols; whitespace never spans a
# piece, so the count of "a\nb" is the count of "a" plus "b" plus the newline
# (0): sections can be counted separately and added.
_PIECE = re.compile(r"[^\W\d_]+|\d+|[^\w\s]|_")


class EstimatingTokenCounter:
    """Words of up to ``chars_per_token`` letters count one token and longer
    words one more per further ``chars_per_token`` letters; digits count one
    per three; each symbol counts one. Additive over whitespace-joined text."""

    def __init__(self, chars_per_token: int = 6) -> None:
        if chars_per_token < 1:
            raise ValueError("chars_per_token must be at least 1")
        self.chars_per_token = chars_per_token
        self.name = f"estimate-v1/{chars_per_token}"
        #: count(a + "\n" + b) == count(a) + count(b): callers may add cached counts
        self.additive = True

    def count(self, text: str) -> int:
        if not text:
            return 0
        cpt = self.chars_per_token
        n = 0
        for m in _PIECE.finditer(text):
            piece = m.group()
            first = piece[0]
            if first.isdigit():
                n += (len(piece) + 2) // 3
            elif first.isalpha():
                n += 1 + (len(piece) - 1) // cpt
            else:
                n += 1
        return n


class CallableTokenCounter:
    """Wrap a real tokenizer: ``CallableTokenCounter(lambda s: len(enc.encode(s)), "cl100k")``."""

    def __init__(self, fn: Callable[[str], int], name: str) -> None:
        self._fn = fn
        self.name = name

    def count(self, text: str) -> int:
        return int(self._fn(text)) if text else 0


def default_counter() -> TokenCounter:
    return EstimatingTokenCounter()
