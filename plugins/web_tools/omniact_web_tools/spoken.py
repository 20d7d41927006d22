"""Sentences a person would say about a tool's answer: whole titles (a list that
does not fit is cut between items, with "and N more"), no field names, no
internal identifiers, times in words a listener follows.

Each tool's ``result_message`` returns one of these; the base class also puts it
in the result's ``answer`` field, which is what a spoken report reads first.
"""

from __future__ import annotations

import re
from datetime import date, datetime, timedelta
from typing import Any, Sequence

__all__ = ["BUDGET", "join_whole", "sentences_within", "spoken_agenda", "spoken_day"]

#: Characters a spoken answer may use (the intent planner's report keeps 240 per tool).
BUDGET = 230


def join_whole(items: Sequence[str], *, budget: int = BUDGET, lead: str = "", sep: str = ", ",
               last: str = " and ", more: str = "more") -> str:
    """``lead`` + as many whole ``items`` as fit in ``budget`` ("a, b and c"),
    then "and N more" for the rest. The first item is always whole."""

    def joined(shown: Sequence[str], hidden: int) -> str:
        if hidden:
            return sep.join(shown) + f" and {hidden} {more}"
        return sep.join(shown[:-1]) + last + shown[-1] if len(shown) > 1 else "".join(shown)

    shown: list[str] = []
    for i, item in enumerate(items):
        if shown and len(lead) + len(joined([*shown, item], len(items) - i - 1)) > budget:
            break
        shown.append(item)
    return lead + joined(shown, len(items) - len(shown))


# A sentence ends at ". " before a capital, but not after a list number ("2. Sort").
_SENTENCE_END = re.compile(r"(?<=[^\d\s][.!?])\s+(?=[A-Z0-9\"'(])")


def sentences_within(text: str, budget: int = BUDGET) -> str:
    """The whole sentences of ``text`` that fit in ``budget``; a first sentence
    longer than that is cut after a whole list step ("; ") or a word, with an ellipsis."""
    text = " ".join(text.split())
    out = ""
    for sentence in _SENTENCE_END.split(text):
        joined = f"{out} {sentence}" if out else sentence
        if len(joined) > budget:
            break
        out = joined
    if out or not text:
        return out
    cut = text[: budget - 1]
    if "; " in cut:  # a list of steps: end after a whole step
        return cut[: cut.rindex("; ")] + " …"
    return cut.rsplit(" ", 1)[0].rstrip(",;:") + "…"


def spoken_day(day: date) -> str:
    """'Tuesday 15 December' (the year only when it matters is left to the caller)."""
    return f"{day:%A} {day.day} {day:%B}"


def _clock(iso: str) -> str:
    return iso[11:16]


def spoken_agenda(result: Any) -> str:
    """'On Tuesday 15 December you have 4 events: Take morning medicine at 08:00, ...'."""
    start = datetime.fromisoformat(result.start)
    end = datetime.fromisoformat(result.end)
    last_day = (end - timedelta(microseconds=1)).date()  # an end at midnight closes the day before
    one_day = last_day == start.date()
    if one_day:
        when = f"on {spoken_day(start.date())}"
    else:
        when = f"between {spoken_day(start.date())} and {spoken_day(last_day)}"
    events = result.events
    if not events:
        return f"Nothing is on your calendar {when}."
    items = []
    for e in events:
        if e.all_day:
            items.append(e.summary + ("" if one_day else f" on {spoken_day(date.fromisoformat(e.start))}") + " (all day)")
        elif one_day:
            items.append(f"{e.summary} at {_clock(e.start)}")
        else:
            items.append(f"{e.summary} on {spoken_day(datetime.fromisoformat(e.start).date())} at {_clock(e.start)}")
    count = ("at least " if getattr(result, "truncated", False) else "") + \
        f"{len(events)} event{'s' if len(events) != 1 else ''}"
    return join_whole(items, lead=f"{when[0].upper()}{when[1:]} you have {count}: ") + "."
