"""Offline data sets and the forgiving name matching the offline providers share.

The data files are JSON inside this package (``omniact_web_tools/data``); a
deployment can replace any of them with ``data_dir`` (a folder holding files of
the same names). Files are read on first use, never at import.
"""

from __future__ import annotations

import copy
import difflib
import json
import re
import unicodedata
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure


__all__ = ["best_match", "load_data", "normalize", "not_found", "tokens"]

_STOP = frozenset(
    "a an the of for to in on at and or my our your me please what whats is are be how do does "
    "simple steps step list checklist show get read tell".split()
)


def normalize(text: str) -> str:
    """Lower case, accents and punctuation removed, single spaces."""
    text = unicodedata.normalize("NFKD", text)
    text = "".join(c for c in text if not unicodedata.combining(c)).lower()
    return " ".join(re.sub(r"[^a-z0-9]+", " ", text).split())


def tokens(text: str) -> set[str]:
    """Content words, with a trailing plural 's' folded (dishes ~ dish)."""
    out = set()
    for word in normalize(text).split():
        if word in _STOP:
            continue
        if len(word) > 4 and word.endswith("es"):
            word = word[:-2]
        elif len(word) > 3 and word.endswith("s"):
            word = word[:-1]
        out.add(word)
    return out


def best_match(query: str, names: Mapping[str, Iterable[str]], *, threshold: float = 0.5) -> Optional[str]:
    """The key of ``names`` (key -> aliases) that ``query`` means, or None.

    Exact normalized name or alias first, then content-word overlap, then a close
    spelling; ties resolve to the first key, so the answer is deterministic.
    """
    q = normalize(query)
    if not q:
        return None
    labels = {key: [normalize(key), *(normalize(a) for a in aliases)] for key, aliases in names.items()}
    for key, forms in labels.items():
        if q in forms:
            return key
    q_tokens = tokens(query)
    best, best_score = None, 0.0
    for key, forms in labels.items():
        for form in forms:
            f_tokens = tokens(form)
            if not q_tokens or not f_tokens:
                continue
            score = len(q_tokens & f_tokens) / len(q_tokens | f_tokens)
            if score > best_score:
                best, best_score = key, score
    if best is not None and best_score >= threshold:
        return best
    every = {form: key for key, forms in labels.items() for form in forms}
    close = difflib.get_close_matches(q, list(every), n=1, cutoff=0.8)
    return every[close[0]] if close else None


def not_found(what: str, query: str, known: Iterable[str]) -> SkillFailure:
    """A NOT_FOUND error that lists what does exist (the closest first)."""
    known = list(known)
    near = difflib.get_close_matches(normalize(query), [normalize(k) for k in known], n=3, cutoff=0.3)
    by_norm = {normalize(k): k for k in known}
    shown = [by_norm[n] for n in near] or known[:5]
    return SkillFailure(ResultCode.NOT_FOUND, f"no {what} called {query!r}; known: {', '.join(shown)}",
                     reason="not_found", known=known[:20])


def load_data(name: str, data_dir: Optional[str] = None) -> Any:
    """The parsed ``<name>.json``: from ``data_dir`` when it has one, else the shipped
    file. A fresh copy each time, so a provider may change it freely."""
    if data_dir:
        path = Path(data_dir).expanduser() / f"{name}.json"
        if path.is_file():
            return copy.deepcopy(_read_path(str(path), path.stat().st_mtime_ns))
    return copy.deepcopy(_read_packaged(name))


@lru_cache(maxsize=64)
def _read_path(path: str, _mtime: int) -> Any:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SkillFailure(ResultCode.UNAVAILABLE, f"offline data file {path} is unreadable: {exc}",
                        reason="config") from None


@lru_cache(maxsize=32)
def _read_packaged(name: str) -> Any:
    ref = resources.files("omniact_web_tools.data").joinpath(f"{name}.json")
    return json.loads(ref.read_text(encoding="utf-8"))
