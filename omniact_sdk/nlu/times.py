"""Times of day in what people say about when a rule holds:
``"after 10 pm"``, ``"past ten at night"``, ``"before seven in the morning"``,
``"between 22:00 and 07:00"``, ``"after midnight"``, ``"half past nine"``.

:func:`find_window` returns the window in minutes since midnight and the
text with the time words taken out, so the rest can be read as a request.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Optional

from .quantities import _TENS, _UNITS

__all__ = ["Window", "find_window"]

_HOUR_WORDS = {**{k: v for k, v in _UNITS.items() if 1 <= v <= 12}, "noon": 12, "midday": 12, "midnight": 0}
_NUM = r"(?:\d{1,2}(?:[:.h]\d{2})?|" + "|".join(sorted(_HOUR_WORDS, key=len, reverse=True)) + r")"
_MIN_WORDS = r"(?:(?:" + "|".join(_TENS) + r")(?:[ -](?:" + "|".join(_UNITS) + r"))?|" + "|".join(_UNITS) + r")"
_SUFFIX = (r"(?:\s*(?P<{0}s>am|pm|a\.m\.?|p\.m\.?|o'?clock|h|hrs|in the morning|in the evening|at night|"
           r"tonight|in the afternoon))?")
_CLOCK = (r"(?:(?P<{0}half>half past |quarter past |quarter to )?(?P<{0}t>" + _NUM + r")(?:\s+(?P<{0}m>" + _MIN_WORDS +
          r"))?" + _SUFFIX + r")")


def _clock(p: str) -> str:
    return _CLOCK.replace("{0}", p)


_BETWEEN = re.compile(r"\b(?:between|from)\s+" + _clock("a") + r"\s+(?:and|to|until|till|til)\s+" +
                      _clock("b") + r"\b", re.I)
_ONE = re.compile(r"\b(?P<dir>after|past|from|since|later than|before|until|till|til|earlier than|by)\s+" +
                  _clock("a") + r"\b", re.I)
_EVENING = ("pm", "p.m", "p.m.", "in the evening", "at night", "tonight", "in the afternoon")
NIGHT_ENDS = 6 * 60  # "no music after 10 pm" holds through the night, until 06:00


@dataclass(frozen=True)
class Window:
    after: Optional[int]   # minutes since midnight, the window opens
    before: Optional[int]  # minutes since midnight, the window closes
    rest: str              # the text without the time words


def _minutes(m: "re.Match[str]", p: str, direction: str) -> Optional[int]:
    raw = m.group(p + "t").lower()
    suffix = (m.group(p + "s") or "").lower().rstrip(".")
    half = (m.group(p + "half") or "").strip().lower()
    words = m.group(p + "m")
    if raw in _HOUR_WORDS:
        hour, minute = _HOUR_WORDS[raw], 0
    else:
        parts = re.split(r"[:.h]", raw)
        hour, minute = int(parts[0]), int(parts[1]) if len(parts) > 1 and parts[1] else 0
    if words:
        ws = re.split(r"[ -]", words.lower())
        minute = sum(_TENS.get(w, 0) + (_UNITS.get(w, 0) if w not in _TENS else 0) for w in ws)
    if hour > 23 or minute > 59:
        return None
    if half == "half past":
        minute = 30
    elif half == "quarter past":
        minute = 15
    elif half == "quarter to":
        hour, minute = (hour - 1) % 24, 45
    if suffix in _EVENING or suffix.startswith("p"):
        if hour < 12:
            hour += 12
    elif suffix.startswith("a") or suffix == "in the morning":
        if hour == 12:
            hour = 0
    elif direction != "range" and raw not in ("noon", "midday", "midnight") and 1 <= hour <= 11 and \
            not re.search(r"[:.h]\d", raw):
        # A bare hour: the evening after "after" ("no music after ten"), the morning
        # with "before" ("not before seven"), as people mean it at home.
        if direction == "after" and hour >= 5:
            hour += 12
    return hour * 60 + minute


def find_window(text: str) -> Window:
    """The time-of-day window a sentence states, or an open one (``after = before = None``)."""
    m = _BETWEEN.search(text)
    if m:
        a, b = _minutes(m, "a", "range"), _minutes(m, "b", "range")
        if a is not None and b is not None:
            if b < a and b + 12 * 60 > a and b < 12 * 60 and not m.group("bs"):
                b += 12 * 60  # "from 9 to 5": the afternoon
            return Window(a, b, _squeeze(text[:m.start()] + " " + text[m.end():]))
    after = before = None
    rest = text
    for m in list(_ONE.finditer(text)):
        d = m.group("dir").lower()
        direction = "after" if d in ("after", "past", "from", "since", "later than") else "before"
        minutes = _minutes(m, "a", direction)
        if minutes is None:
            continue
        if direction == "after":
            after = minutes
        else:
            before = minutes or 24 * 60  # "before midnight": the whole evening
        rest = rest.replace(m.group(0), " ")
    if after is not None and before is None and (after >= 18 * 60 or after < NIGHT_ENDS):
        before = NIGHT_ENDS  # an evening or night start runs through the night
    return Window(after, before, _squeeze(rest))


def _squeeze(text: str) -> str:
    return re.sub(r"\s+([,.!?])", r"\1", " ".join(text.split())).strip(" ,")
