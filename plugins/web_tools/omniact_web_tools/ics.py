"""iCalendar (RFC 5545) events in a time window, through ``icalendar`` and
``recurring-ical-events``: every RRULE/RDATE, EXDATE, RECURRENCE-ID override
and VTIMEZONE is theirs to get right. This module only picks the occurrences
that overlap the window, drops cancelled ones, and puts every time in the
deployment's zone (floating times and all-day dates are taken to be in it).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import date, datetime, time, timedelta, tzinfo
from typing import Any, Iterable, Optional

__all__ = ["CalendarEvent", "IcsError", "events_between", "events_in"]

#: Occurrences kept per calendar: more than any answer lists (max_events is at most 500).
MAX_OCCURRENCES = 1000
# Occurrences come in start order as the library sees them; floating and all-day
# ones are placed in the deployment's zone only here, so the scan runs a little
# wider than the window (zone offsets differ by at most 26 hours).
_MARGIN = timedelta(days=2)


class IcsError(ValueError):
    """The text is not a usable iCalendar file."""


@dataclass(frozen=True)
class CalendarEvent:
    summary: str
    start: datetime  # aware, in the deployment's zone
    end: datetime  # aware, in the deployment's zone
    all_day: bool
    location: Optional[str]


def _aware(value: date | datetime, tz: tzinfo) -> tuple[datetime, bool]:
    """A DATE or DATE-TIME as an aware datetime in ``tz`` and whether it was a DATE."""
    if not isinstance(value, datetime):
        return datetime.combine(value, time(0), tzinfo=tz), True
    if value.tzinfo is None:  # floating: "the same wall time wherever you are"
        return value.replace(tzinfo=tz), False
    return value.astimezone(tz), False


def _text(component: Any, name: str) -> Optional[str]:
    value = component.get(name)
    if value is None:
        return None
    text = " ".join(str(value).split())
    return text or None


def events_in(text: str | bytes, start: datetime, end: datetime, tz: tzinfo,
              limit: int = MAX_OCCURRENCES) -> list[CalendarEvent]:
    """The first ``limit`` occurrences in one calendar that overlap ``[start, end)``,
    in start order; IcsError if the text is not a calendar. ``start``/``end`` must be aware."""
    import icalendar  # imported on first use: plugin discovery stays fast
    import recurring_ical_events as recurring

    raw = text.encode("utf-8") if isinstance(text, str) else text
    if not raw.lstrip(b"\xef\xbb\xbf \r\n\t").upper().startswith(b"BEGIN:VCALENDAR"):
        raise IcsError("not an iCalendar file (it does not start with BEGIN:VCALENDAR)")
    try:
        calendars = icalendar.Calendar.from_ical(raw, multiple=True)
    except ValueError as exc:
        raise IcsError(f"unreadable calendar ({str(exc)[:120]})") from None
    out: list[CalendarEvent] = []
    for cal in calendars:
        found: list[CalendarEvent] = []
        try:
            for ev in recurring.of(cal).after(start - _MARGIN):  # lazy, in start order
                if _start_of(ev, tz) >= end + _MARGIN or len(found) >= limit:
                    break
                found.extend(_occurrence(ev, start, end, tz))
        except Exception as exc:  # the libraries raise several types for malformed rules
            raise IcsError(f"cannot expand the calendar ({type(exc).__name__}: {str(exc)[:120]})") from None
        out.extend(found)
    out.sort(key=lambda e: (e.start, e.summary))
    return out[:limit]


def _start_of(ev: Any, tz: tzinfo) -> datetime:
    value = ev.get("DTSTART")
    return _aware(value.dt, tz)[0] if value is not None else datetime.max.replace(tzinfo=tz)


def _occurrence(ev: Any, start: datetime, end: datetime, tz: tzinfo) -> Iterable[CalendarEvent]:
    if str(ev.get("STATUS", "")).upper() == "CANCELLED" or ev.get("DTSTART") is None:
        return ()
    begin, all_day = _aware(ev["DTSTART"].dt, tz)
    if ev.get("DTEND") is not None:
        finish, _ = _aware(ev["DTEND"].dt, tz)
    elif ev.get("DURATION") is not None:
        finish = begin + ev["DURATION"].dt
    else:
        finish = begin + (timedelta(days=1) if all_day else timedelta(0))
    instant = finish <= begin
    if not (begin < end and (finish > start or (instant and begin >= start))):
        return ()
    return (CalendarEvent(_text(ev, "SUMMARY") or "(no title)", begin, max(finish, begin), all_day,
                          _text(ev, "LOCATION")),)


def events_between(texts: str | bytes | Iterable[str | bytes], start: datetime, end: datetime,
                   tz: tzinfo, limit: int = MAX_OCCURRENCES) -> list[CalendarEvent]:
    """:func:`events_in` over one calendar or several (CalDAV returns one per event),
    merged, sorted and cut to the first ``limit``."""
    if isinstance(texts, (str, bytes)):
        return events_in(texts, start, end, tz, limit)
    out: list[CalendarEvent] = []
    for text in texts:
        out.extend(events_in(text, start, end, tz, limit))
    out.sort(key=lambda e: (e.start, e.summary))
    return out[:limit]
