"""Split a request into clause atoms at "then", "and", commas, "after that".

The split is deliberately eager: the matcher joins neighbouring atoms back
together when only the joined text matches a template ("pick up the pillbox
from the tray and put it into the basket" is one clause). Each atom keeps the
connector in front of it so that a joined clause reads as it was spoken.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from .text import normalize

# Longest connectors first so "and then" is not split into "and" + "then".
_CONNECTORS = (
    "and after that", "and then", "and finally", "and also", "after that", "afterwards", "and", "then",
    "finally",
)
_SPLIT = re.compile(
    r"\s*(?:,\s*)?(?<![\w'])(" + "|".join(re.escape(c) for c in _CONNECTORS) + r")(?![\w'])\s*"
    r"|\s*(?<!\d),(?!\d)\s*|\s*,(?=\s)\s*"  # "up to 26, I just ..." splits; "1,000" does not
)
_POLITE_PREFIX = re.compile(
    r"^(?:(?:hey|ok|okay|hi)\s+(?:robot|omniact)\s*)?(?:please\s+|can you\s+|could you\s+|would you\s+|"
    r"will you\s+|i want you to\s+|i would like you to\s+|i'd like you to\s+|i need you to\s+)*"
)
_POLITE_SUFFIX = re.compile(r"\s+(?:please|thanks|thank you)$")


@dataclass(frozen=True)
class Atom:
    """A piece of the request and the connector that preceded it ("" for the first)."""

    text: str
    connector: str = ""


def strip_polite(text: str) -> str:
    t = _POLITE_PREFIX.sub("", text.strip())
    return _POLITE_SUFFIX.sub("", t).strip()


def split_atoms(request: str) -> list[Atom]:
    """``"check the weather, then turn on the light"`` -> two atoms."""
    text = normalize(request, keep_commas=True)
    atoms: list[Atom] = []
    pos = 0
    connector = ""
    for m in _SPLIT.finditer(text):
        piece = text[pos:m.start()].strip()
        if piece:
            atoms.append(Atom(strip_polite(piece), connector))
            connector = (m.group(1) or ",").strip()
        elif m.group(1):  # ", and" / ", then": keep the word, not the comma
            connector = m.group(1).strip()
        pos = m.end()
    tail = text[pos:].strip()
    if tail:
        atoms.append(Atom(strip_polite(tail), connector))
    return [a for a in atoms if a.text]


def join_atoms(atoms: list[Atom]) -> str:
    """The text of several neighbouring atoms as one clause."""
    out = atoms[0].text
    for atom in atoms[1:]:
        sep = " " if atom.connector in ("", ",") else f" {atom.connector} "
        out += sep + atom.text
    return out
