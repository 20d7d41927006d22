"""Numbers in running text, written or spoken, with their unit:
``"seventy five percent"`` -> 75 %, ``"22 degrees"`` -> 22 °C, ``"half"`` -> 50 %."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

_UNITS = {
    "zero": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8,
    "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13, "fourteen": 14, "fifteen": 15,
    "sixteen": 16, "seventeen": 17, "eighteen": 18, "nineteen": 19,
}
_TENS = {"twenty": 20, "thirty": 30, "forty": 40, "fourty": 40, "fifty": 50, "sixty": 60, "seventy": 70,
         "eighty": 80, "ninety": 90}
_PERCENT = ("%", "percent", "pct", "per")
_SHARE_COUNTS = {"a": 1, "one": 1, "two": 2, "three": 3}
_DEGREES = ("degrees", "degree", "°", "deg", "celsius", "centigrade", "c")


@dataclass(frozen=True)
class Quantity:
    value: float
    unit: str          # "%", "°C" or ""
    start: int
    end: int           # token span [start, end)

    @property
    def integer(self) -> Optional[int]:
        return int(self.value) if float(self.value).is_integer() else None


def _number_at(toks: Sequence[str], i: int) -> Optional[tuple[float, int]]:
    t = toks[i]
    try:
        return float(t.replace(",", ".")), i + 1
    except ValueError:
        pass
    if t == "full" and i > 0 and toks[i - 1] in ("on", "at", "to"):  # "put the light on full"
        return 100.0, i + 1
    # "about a quarter", "three quarters", "a third": shares of the whole, in percent.
    if t in ("quarter", "quarters", "third", "thirds") and i > 0 and toks[i - 1] in _SHARE_COUNTS:
        part = 25.0 if t.startswith("quarter") else 100 / 3
        return round(part * _SHARE_COUNTS[toks[i - 1]]), i + 1
    if t in ("a", "one", "two", "three") and i + 1 < len(toks) and toks[i + 1] in ("quarter", "quarters", "third",
                                                                                  "thirds"):
        return None  # counted with the share word that follows
    if t == "half" and (i == 0 or toks[i - 1] in ("to", "at", "a", "by", "half", "about")):
        return 50.0, i + 1 if i + 1 >= len(toks) or toks[i + 1] != "way" else i + 2
    if t not in _UNITS and t not in _TENS and t != "hundred":
        return None
    total, j = 0.0, i
    while j < len(toks):
        w = toks[j]
        if w in _TENS:
            total += _TENS[w]
        elif w in _UNITS and (j == i or toks[j - 1] in _TENS or toks[j - 1] == "hundred" or toks[j - 1] == "and"):
            total += _UNITS[w]
        elif w == "hundred":
            total = (total or 1) * 100
        elif w == "and" and j > i and j + 1 < len(toks) and (toks[j + 1] in _UNITS or toks[j + 1] in _TENS):
            pass
        else:
            break
        j += 1
    if toks[i] == "one" and (j >= len(toks) or toks[j] not in _PERCENT + _DEGREES) and j == i + 1:
        return None  # "one" is usually a pronoun ("the blue one"), not a quantity
    return total, j


def find_quantities(toks: Sequence[str]) -> list[Quantity]:
    out: list[Quantity] = []
    i = 0
    while i < len(toks):
        hit = _number_at(toks, i)
        if hit is None:
            i += 1
            continue
        value, j = hit
        unit = ""
        if j < len(toks) and toks[j] in _PERCENT:
            unit, j = "%", j + (2 if toks[j] == "per" and j + 1 < len(toks) and toks[j + 1] == "cent" else 1)
        elif j < len(toks) and toks[j] in _DEGREES:
            unit = "°C"
            j += 1
            if j < len(toks) and toks[j] in ("celsius", "c", "centigrade"):
                j += 1
        elif toks[i] in ("half", "full", "quarter", "quarters", "third", "thirds"):
            unit = "%"
        out.append(Quantity(value, unit, i, j))
        i = j
    return out
