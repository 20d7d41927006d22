"""A small iCalendar (RFC 5545) reader: VEVENTs with their times, expanded over
a window. Supports DATE and DATE-TIME values (UTC, TZID, floating), DTEND or
DURATION, STATUS:CANCELLED, EXDATE and the common RRULE subset (FREQ
DAILY/WEEKLY/MONTHLY/YEARLY with INTERVAL, COUNT, UNTIL and, for WEEKLY, BYDAY).
Other RRULE parts (BYMONTHDAY, BYSETPOS, ...) are not expanded: such events show
their first occurrence only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import date, datetime, time, timedelta, tzinfo
from typing import Iterator, Optional
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

__all__ = ["CalendarEvent", "IcsError", "events_between", "parse_ics"]

_DAYS = {"MO": 0, "TU": 1, "WE": 2, "TH": 3, "FR": 4, "SA": 5, "SU": 6}
_DURATION = re.compile(r"^([+-])?P(?:(\d+)W)?(?:(\d+)D)?(?:T(?:(\d+)H)?(?:(\d+)M)?(?:(\d+)S)?)?$")
_MAX_OCCURRENCES = 2000


class IcsError(ValueError):
    """The text is not a usable iCalendar file."""


@dataclass(frozen=True)
class CalendarEvent:
    summary: str
    start: datetime  # aware
    end: datetime  # aware
    all_day: bool
    location: Optional[str]


@dataclass
class _Raw:
    props: dict[str, tuple[dict[str, str], str]]
    exdates: list[tuple[dict[str, str], str]]


def _unfold(text: str) -> list[str]:
    lines: list[str] = []
    for line in text.replace("\r\n", "\n").replace("\r", "\n").split("\n"):
        if line[:1] in (" ", "\t") and lines:
            lines[-1] += line[1:]
        elif line:
            lines.append(line)
    return lines


def _split(line: str) -> tuple[str, dict[str, str], str]:
    head, sep, value = line.partition(":")
    if not sep:
        raise IcsError(f"line without ':' {line[:40]!r}")
    name, *params = head.split(";")
    pdict = {}
    for p in params:
        k, _, v = p.partition("=")
        pdict[k.upper()] = v.strip('"')
    return name.upper(), pdict, value


def _unescape(value: str) -> str:
    return re.sub(r"\\([\\;,nN])", lambda m: "\n" if m[1] in "nN" else m[1], value)


def parse_ics(text: str) -> list[_Raw]:
    """The raw VEVENTs of a calendar; IcsError if it is not one."""
    lines = _unfold(text)
    if not lines or lines[0].strip().upper() != "BEGIN:VCALENDAR":
        raise IcsError("not an iCalendar file (it does not start with BEGIN:VCALENDAR)")
    events: list[_Raw] = []
    current: Optional[_Raw] = None
    depth = 0  # nested components inside a VEVENT (VALARM) are skipped
    for line in lines:
        name, params, value = _split(line)
        if name == "BEGIN":
            if value.upper() == "VEVENT" and current is None:
                current = _Raw({}, [])
            elif current is not None:
                depth += 1
        elif name == "END":
            if current is not None and depth:
                depth -= 1
            elif current is not None and value.upper() == "VEVENT":
                events.append(current)
                current = None
        elif current is not None and not depth:
            if name == "EXDATE":
                current.exdates.append((params, value))
            else:
                current.props.setdefault(name, (params, value))
    return events


def _when(params: dict[str, str], value: str, default_tz: tzinfo) -> tuple[datetime, bool]:
    """An aware datetime and whether the value was a DATE (all-day)."""
    value = value.strip()
    try:
        if params.get("VALUE", "").upper() == "DATE" or re.fullmatch(r"\d{8}", value):
            d = datetime.strptime(value[:8], "%Y%m%d")
            return d.replace(tzinfo=default_tz), True
        utc = value.endswith("Z")
        dt = datetime.strptime(value.rstrip("Z")[:15], "%Y%m%dT%H%M%S")
    except ValueError:
        raise IcsError(f"bad date {value!r}") from None
    if utc:
        return dt.replace(tzinfo=ZoneInfo("UTC")), False
    if "TZID" in params:
        try:
            return dt.replace(tzinfo=ZoneInfo(params["TZID"])), False
        except (ZoneInfoNotFoundError, ValueError):
            pass  # a Windows zone name or a custom VTIMEZONE: treat as the deployment's zone
    return dt.replace(tzinfo=default_tz), False


def _duration(value: str) -> timedelta:
    m = _DURATION.match(value.strip())
    if not m:
        raise IcsError(f"bad duration {value!r}")
    sign = -1 if m[1] == "-" else 1
    w, d, h, mi, s = (int(x or 0) for x in m.groups()[1:])
    return sign * timedelta(weeks=w, days=d, hours=h, minutes=mi, seconds=s)


def _add_months(dt: datetime, months: int) -> Optional[datetime]:
    y, m = divmod(dt.month - 1 + months, 12)
    try:
        return dt.replace(year=dt.year + y, month=m + 1)
    except ValueError:  # Feb 30th etc.: RFC 5545 skips such instances
        return None


def _occurrences(start: datetime, rule: Optional[str], default_tz: tzinfo, until_window: datetime) -> Iterator[datetime]:
    if not rule:
        yield start
        return
    parts = dict(p.partition("=")[::2] for p in rule.upper().split(";") if p)
    freq = parts.get("FREQ", "")
    interval = max(1, int(parts.get("INTERVAL", "1") or 1))
    count = int(parts["COUNT"]) if parts.get("COUNT", "").isdigit() else None
    until = None
    if parts.get("UNTIL"):
        until, _ = _when({}, parts["UNTIL"], default_tz)
        if len(parts["UNTIL"]) == 8:
            until += timedelta(days=1) - timedelta(seconds=1)
    if freq not in ("DAILY", "WEEKLY", "MONTHLY", "YEARLY") or any(k in parts for k in ("BYMONTHDAY", "BYSETPOS")):
        yield start
        return
    byday = sorted(_DAYS[d[-2:]] for d in parts.get("BYDAY", "").split(",") if d[-2:] in _DAYS)
    emitted = 0
    step = 0
    while emitted < _MAX_OCCURRENCES:
        if freq == "DAILY":
            candidates = [start + timedelta(days=step * interval)]
        elif freq == "WEEKLY":
            week0 = start - timedelta(days=start.weekday()) + timedelta(weeks=step * interval)
            days = byday or [start.weekday()]
            candidates = [week0 + timedelta(days=d) for d in days]
        else:
            months = step * interval * (12 if freq == "YEARLY" else 1)
            c = _add_months(start, months)
            candidates = [c] if c is not None else []
        step += 1
        for c in candidates:
            if c < start:
                continue
            if (until is not None and c > until) or (count is not None and emitted >= count) or c > until_window:
                return
            emitted += 1
            yield c


def events_between(text: str, start: datetime, end: datetime, default_tz: tzinfo) -> list[CalendarEvent]:
    """Every occurrence that overlaps ``[start, end)``, sorted by start."""
    out: list[CalendarEvent] = []
    for raw in parse_ics(text):
        p = raw.props
        if "DTSTART" not in p or p.get("STATUS", ({}, ""))[1].upper() == "CANCELLED":
            continue
        dtstart, all_day = _when(*p["DTSTART"], default_tz)
        if "DTEND" in p:
            length = _when(*p["DTEND"], default_tz)[0] - dtstart
        elif "DURATION" in p:
            length = _duration(p["DURATION"][1])
        else:
            length = timedelta(days=1) if all_day else timedelta(0)
        excluded = set()
        for params, value in raw.exdates:
            for v in value.split(","):
                excluded.add(_when(params, v, default_tz)[0])
        rule = p.get("RRULE", ({}, ""))[1]
        summary = _unescape(p.get("SUMMARY", ({}, "(no title)"))[1])
        location = _unescape(p["LOCATION"][1]) if "LOCATION" in p else None
        for occ in _occurrences(dtstart, rule, default_tz, end):
            if occ in excluded:
                continue
            occ_end = occ + length
            if occ < end and (occ_end > start or (length == timedelta(0) and occ >= start)):
                out.append(CalendarEvent(summary, occ, occ_end, all_day, location))
    out.sort(key=lambda e: (e.start, e.summary))
    return out


def day_bounds(day: date, tz: tzinfo) -> tuple[datetime, datetime]:
    start = datetime.combine(day, time(0), tzinfo=tz)
    return start, start + timedelta(days=1)
