"""Entity linking: which of the deployment's names a piece of text mentions.

The world is the planners' ``dict[str, list[str]]`` (``"canonical|alias"``
entries). A mention is found by exact phrase (names, aliases, plurals,
possessives, the generic household synonyms of :mod:`.lexicon`), then by
spelling (typos: rapidfuzz when installed, difflib otherwise). Meaning-based
linking of a word the world does not list (``"novel"`` -> ``book``) is
:meth:`EntityLinker.by_meaning`, used only where a slot needs a name, with a
calibrated threshold and margin so that an unknown thing stays unknown.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

from .lexicon import DETERMINERS, SYNONYMS

_TOKEN = re.compile(r"\d+[.,]\d+(?![^\W_])|[^\W_]+(?:'[^\W_]+)?|%|°")


def tokens(text: str) -> list[str]:
    """Lower-case word tokens; possessive ``'s`` dropped, ``-``/``_`` split."""
    t = text.lower().replace("’", "'").replace("_", " ").replace("-", " ")
    out = []
    for tok in _TOKEN.findall(t):
        if tok.endswith("'s"):
            tok = tok[:-2]
        elif "'" in tok and tok.split("'")[1] not in ("t", "m", "re", "ll", "ve", "d"):
            tok = tok.replace("'", "")
        out.append(tok)
    return out


def plural(word: str) -> str:
    if re.search(r"(s|x|z|ch|sh)$", word):
        return word + "es"
    if re.search(r"[^aeiou]y$", word):
        return word[:-1] + "ies"
    return word + "s"


def names_of(entry: str) -> list[str]:
    return [n.strip() for n in entry.split("|") if n.strip()]


ORDINALS = {"first": 1, "second": 2, "third": 3, "fourth": 4, "1st": 1, "2nd": 2, "3rd": 3, "4th": 4,
            "other": 2}
CARDINALS = {"one": 1, "two": 2, "three": 3, "four": 4}


@dataclass(frozen=True)
class Entry:
    key: str          # world list: devices, places, objects, containers, ...
    canonical: str    # first name of the entry
    entry: str        # the raw "canonical|alias" text


@dataclass
class Mention:
    start: int
    end: int          # token span [start, end)
    text: str
    entries: list[Entry] = field(default_factory=list)
    score: float = 1.0
    plural: bool = False

    def of(self, *keys: str) -> list[Entry]:
        return [e for e in self.entries if e.key in keys]

    @property
    def keys(self) -> set[str]:
        return {e.key for e in self.entries}


class EntityLinker:
    """Index of a world's names; :meth:`find` lists the mentions in a token list."""

    def __init__(self, world: Mapping[str, Sequence[str]], *, keys: Optional[Sequence[str]] = None,
                 fuzzy_cutoff: float = 80.0) -> None:
        self.world = {k: list(v) for k, v in world.items()}
        self.fuzzy_cutoff = fuzzy_cutoff
        self.index: dict[tuple[str, ...], list[tuple[Entry, bool]]] = {}
        for key, entries in self.world.items():
            if keys is not None and key not in keys:
                continue
            for raw in entries:
                names = names_of(raw)
                if not names:
                    continue
                entry = Entry(key=key, canonical=names[0], entry=raw)
                for name in names:
                    toks = tuple(tokens(name))
                    if not toks:
                        continue
                    self._add(toks, entry, False)
                    self._add(toks[:-1] + (plural(toks[-1]),), entry, True)
        # Generic synonyms point at whatever the world calls the same thing:
        # "couch" -> the sofa entry, "living room lamp" -> the living room light.
        for src, dst in SYNONYMS.items():
            s, d = tuple(tokens(src)), tuple(tokens(dst))
            for phrase, hits in list(self.index.items()):
                if phrase == d:
                    variant = s
                else:
                    at = next((i for i in range(len(phrase) - len(d) + 1) if phrase[i:i + len(d)] == d), -1)
                    if at < 0 or len(phrase) == len(d):
                        continue
                    variant = phrase[:at] + s + phrase[at + len(d):]
                for entry, pl in hits:
                    if not pl:
                        self._add(variant, entry, False)
        self._phrases = list(self.index)
        self.max_len = max((len(p) for p in self._phrases), default=1)

    def _add(self, phrase: tuple[str, ...], entry: Entry, is_plural: bool) -> None:
        hits = self.index.setdefault(phrase, [])
        if all(e != entry for e, _ in hits):
            hits.append((entry, is_plural))

    def entries(self, key: str) -> list[Entry]:
        return [Entry(key, names_of(e)[0], e) for e in self.world.get(key, []) if names_of(e)]

    def numbered(self, toks: Sequence[str]) -> list[str]:
        """"the first bowl" / "bowl one" -> "bowl 1" where the world numbers its instances."""
        out = list(toks)
        for i, t in enumerate(out):
            n = ORDINALS.get(t)
            if n is not None and i + 1 < len(out) and (out[i + 1], str(n)) in self.index:
                out[i], out[i + 1] = out[i + 1], str(n)
            elif t in CARDINALS and i > 0 and (out[i - 1], str(CARDINALS[t])) in self.index:
                out[i] = str(CARDINALS[t])
        return out

    def find(self, toks: Sequence[str], *, fuzzy: bool = True) -> list[Mention]:
        """Non-overlapping mentions, longest phrase first, left to right."""
        out: list[Mention] = []
        i, n = 0, len(toks)
        while i < n:
            hit = None
            for length in range(min(self.max_len, n - i), 0, -1):
                phrase = tuple(toks[i:i + length])
                if phrase in self.index:
                    pairs = self.index[phrase]
                    hit = Mention(i, i + length, " ".join(phrase), [e for e, _ in pairs], 1.0,
                                  plural=all(pl for _, pl in pairs))
                    break
            if hit is None and fuzzy and toks[i] not in DETERMINERS:
                hit = self._fuzzy(toks, i)
            if hit is not None:
                out.append(hit)
                i = hit.end
            else:
                i += 1
        return out

    def _fuzzy(self, toks: Sequence[str], i: int) -> Optional[Mention]:
        best: Optional[Mention] = None
        for length in range(min(3, len(toks) - i), 0, -1):
            phrase = " ".join(toks[i:i + length])
            if len(phrase) < 5 or any(c.isdigit() for c in phrase):
                continue
            for cand in self._phrases:
                if len(cand) != length:
                    continue
                score = _ratio(phrase, " ".join(cand))
                if score >= self.fuzzy_cutoff and (best is None or score > best.score * 100):
                    pairs = self.index[cand]
                    best = Mention(i, i + length, phrase, [e for e, _ in pairs], score / 100.0,
                                   plural=all(pl for _, pl in pairs))
            if best is not None:
                return best
        return None

    def by_meaning(self, phrase: str, key: str, encoder: object, *, threshold: float = 0.7,
                   margin: float = 0.08) -> Optional[Entry]:
        """The entry of ``key`` whose names mean what ``phrase`` says, if one clearly does."""
        entries = self.entries(key)
        if not entries or not phrase.strip():
            return None
        labels: list[tuple[Entry, str]] = [(e, n) for e in entries for n in names_of(e.entry)]
        vecs = encoder.encode([phrase] + [n for _, n in labels])  # type: ignore[attr-defined]
        sims = vecs[1:] @ vecs[0]
        per: dict[str, float] = {}
        for (e, _), s in zip(labels, sims):
            per[e.canonical] = max(per.get(e.canonical, -1.0), float(s))
        ranked = sorted(per.items(), key=lambda kv: -kv[1])
        top, score = ranked[0]
        second = ranked[1][1] if len(ranked) > 1 else -1.0
        if score >= threshold and score - second >= margin:
            return next(e for e in entries if e.canonical == top)
        return None


def _ratio(a: str, b: str) -> float:
    try:
        from rapidfuzz import fuzz

        return float(fuzz.ratio(a, b))
    except ImportError:  # pragma: no cover - rapidfuzz is in the nlu extra
        import difflib

        return 100.0 * difflib.SequenceMatcher(None, a, b).ratio()
