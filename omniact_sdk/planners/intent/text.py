"""Text normalisation for matching, and spoken numbers ("eighty five" -> 85)."""

from __future__ import annotations

import re
from typing import Optional

_UNITS = {
    "zero": 0, "oh": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
    "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13, "fourteen": 14,
    "fifteen": 15, "sixteen": 16, "seventeen": 17, "eighteen": 18, "nineteen": 19,
}
_TENS = {"twenty": 20, "thirty": 30, "forty": 40, "fifty": 50, "sixty": 60, "seventy": 70,
         "eighty": 80, "ninety": 90}
NUMBER_WORDS = frozenset(_UNITS) | frozenset(_TENS) | {"hundred", "a"}

_PUNCT = re.compile(r"[\"“”!?;:()\[\]{}]")
_SPACES = re.compile(r"\s+")


def normalize(text: str, *, keep_commas: bool = False) -> str:
    """Lower case, typographic quotes folded, sentence punctuation dropped.

    Commas and periods inside numbers survive ("2.5"); ``%``, ``°``, hyphens
    and apostrophes are kept because templates may spell them.
    """
    # Double quotes become single ones: a quoted title or message keeps its marks for the parser.
    t = re.sub(r'["“”]', "'", text.replace("’", "'").replace("‘", "'")).lower()
    if keep_commas:  # sentence ends separate clauses like commas do
        t = re.sub(r"[!?;]|(?<!\d)[.](?!\d)|[.]$", ",", t)
    t = _PUNCT.sub(" ", t)
    t = re.sub(r"(?<!\d)[.](?!\d)|[.]$", " ", t)
    t = re.sub(r"(?<!\d),(?!\d)|,$", " , " if keep_commas else " ", t)
    t = re.sub(r"(\d)\s*°\s*c\b", r"\1 °c", t)
    return _SPACES.sub(" ", t).strip()


def words_to_number(text: str) -> Optional[float]:
    """``"eighty five"`` -> 85, ``"one hundred"`` -> 100, ``"55"`` -> 55; None if not a number."""
    t = text.strip().lower().replace("-", " ")
    try:
        return float(t)
    except ValueError:
        pass
    words = [w for w in t.split() if w != "and"]
    if not words or any(w not in NUMBER_WORDS for w in words):
        return None
    total, current = 0, 0
    for w in words:
        if w == "a":
            current = current or 1
        elif w == "hundred":
            current = (current or 1) * 100
        elif w in _TENS:
            current += _TENS[w]
        else:
            current += _UNITS[w]
    return float(total + current)


_QUANTITY = re.compile(
    r"^(?P<num>-?\d+(?:\.\d+)?|[a-z\- ]+?)\s*"
    r"(?P<unit>%|percent|per cent|°c|°|degrees?(?: celsius| centigrade| c)?|celsius|c)?$"
)


def parse_quantity(text: str) -> Optional[tuple[float, str]]:
    """``"80%"`` -> (80, "%"), ``"55 degrees"`` -> (55, "°C"), ``"seven"`` -> (7, "")."""
    m = _QUANTITY.match(normalize(text))
    if not m:
        return None
    value = words_to_number(m.group("num"))
    if value is None:
        return None
    unit = m.group("unit") or ""
    if unit in ("%", "percent", "per cent"):
        return value, "%"
    if unit:
        return value, "°C"
    return value, ""


def format_number(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def canonical_quantity(text: str) -> str:
    """Spoken or written quantities in one spelling ("fifty five degrees" -> "55°C");
    other text unchanged."""
    q = parse_quantity(text)
    if q is None:
        return text.strip()
    value, unit = q
    return format_number(value) + unit


_UNIT_WORDS = [
    (re.compile(r"\b(?:per ?cent)\b"), "%"),
    (re.compile(r"\b(?:degrees? (?:celsius|centigrade|c)|degrees?|celsius|centigrade)\b|°\s*c\b|°"), "°c"),
]


def canonical_units(text: str) -> str:
    """Units in one spelling on both sides of matching: "percent" -> "%", "degrees" -> "°c"."""
    for pattern, repl in _UNIT_WORDS:
        text = pattern.sub(repl, text)
    return text


def _outside_braces(template: str, fn) -> str:  # type: ignore[no-untyped-def]
    parts = re.split(r"(\{[^}]*\})", template)
    return "".join(p if p.startswith("{") else fn(p) for p in parts)


def canonical_template_units(template: str) -> str:
    return _outside_braces(template, canonical_units)
