"""``calendar_events(start, end)``: events in a time window, from a CalDAV
collection (a ``calendar-query`` REPORT with a time range: Radicale, Nextcloud,
Baïkal), an iCalendar (ICS) URL (a server's export, Google's secret address),
or offline data. Recurrences, overrides and time zones are expanded by
``recurring-ical-events`` (:mod:`..ics`); times are given in the deployment's zone.
"""

from __future__ import annotations

import base64
import importlib.util
from datetime import datetime, time, timedelta, tzinfo
from typing import Any, Callable, ClassVar, Literal, Optional
from urllib.parse import unquote, urlsplit, urlunsplit

from pydantic import BaseModel, Field, field_validator

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import MissingExtraError, SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool
from ..caldav_query import query_calendar
from ..ics import CalendarEvent, IcsError, events_between
from ..safe_http import redact
from ..settings import ToolSettings
from ..spoken import spoken_agenda

MAX_SPAN = timedelta(days=62)
_WORDS = {"now": 0, "today": 0, "tomorrow": 1, "yesterday": -1}


class Params(SkillParams):
    start: Optional[str] = Field(default=None, max_length=40,
                                 description="ISO date or date-time, or today/tomorrow/now; empty: now.")
    end: Optional[str] = Field(default=None, max_length=40,
                               description="ISO date (inclusive) or date-time, or today/tomorrow; empty: end of start's day.")

    @field_validator("start", "end")
    @classmethod
    def _readable(cls, value: Optional[str]) -> Optional[str]:
        if value is None or not value.strip():
            return None
        text = value.strip()
        if text.lower() in _WORDS:
            return text.lower()
        try:
            datetime.fromisoformat(text)
        except ValueError:
            raise ValueError("use an ISO date (2026-05-01), date-time (2026-05-01T09:00) or today/tomorrow/now") from None
        return text


class Event(ResultModel):
    summary: str
    start: str
    end: str
    all_day: bool
    location: Optional[str]


class Result(ResultModel):
    start: str
    end: str
    events: list[Event]
    truncated: bool = False  # more events than max_events: these are the first ones


class Settings(ToolSettings):
    max_events: int = Field(default=50, ge=1, le=500)
    username: Optional[str] = Field(default=None, min_length=1, max_length=200,
                                    description="with the secret (api_key_env) as password: HTTP Basic auth")
    auth: Literal["auto", "basic", "bearer"] = Field(
        default="auto", description="auto: Basic when a username is set (or in the URL), else Bearer")


def credentials(env: ToolEnv) -> tuple[str, dict[str, str]]:
    """The URL to request (user info removed) and the Authorization header for it.

    Basic takes ``username`` + the secret, or ``https://user:pass@host/...``;
    Bearer takes the secret alone (a token, e.g. for a proxy in front of the server).
    """
    s: Settings = env.settings  # type: ignore[assignment]
    parts = urlsplit(env.url())
    url = urlunsplit(parts._replace(netloc=parts.netloc.rpartition("@")[2]))
    user = s.username or (unquote(parts.username) if parts.username else None)
    secret = env.api_key() or (unquote(parts.password) if parts.password else None)
    mode = s.auth if s.auth != "auto" else ("basic" if user else "bearer")
    if mode == "basic":
        if not user or secret is None:
            raise SkillFailure(ResultCode.UNAVAILABLE, f"settings.web_tools.{env.tool}: Basic auth needs username "
                               "and a password in api_key_env", reason="config")
        token = base64.b64encode(f"{user}:{secret}".encode("utf-8")).decode("ascii")
        return url, {"Authorization": f"Basic {token}"}
    return url, ({"Authorization": f"Bearer {secret}"} if secret else {})


def resolve(text: Optional[str], now: datetime, tz: tzinfo) -> tuple[datetime, bool]:
    """An aware moment and whether it named a whole day."""
    if text is None or text == "now":
        return now, False
    if text in _WORDS:
        day = now.date() + timedelta(days=_WORDS[text])
        return datetime.combine(day, time(0), tzinfo=tz), True
    value = datetime.fromisoformat(text)
    whole_day = len(text) == 10
    return (value if value.tzinfo is not None else value.replace(tzinfo=tz)), whole_day


def window(params: Params, now: datetime, tz: tzinfo) -> tuple[datetime, datetime]:
    start, start_day = resolve(params.start, now, tz)
    if params.end is None:
        day_start = datetime.combine(start.date(), time(0), tzinfo=start.tzinfo)
        end = day_start + timedelta(days=1)
    else:
        end, end_day = resolve(params.end, now, tz)
        if end_day:
            end += timedelta(days=1)  # an end date includes that whole day
    if end <= start:
        raise SkillFailure(ResultCode.INVALID, f"end ({end.isoformat()}) is not after start ({start.isoformat()})",
                        reason="bad_window")
    if end - start > MAX_SPAN:
        raise SkillFailure(ResultCode.INVALID, f"the window is longer than {MAX_SPAN.days} days; ask for a shorter one",
                        reason="bad_window")
    return start, end


def _event(e: CalendarEvent) -> Event:
    if e.all_day:
        return Event(summary=e.summary, start=e.start.date().isoformat(), end=e.end.date().isoformat(),
                     all_day=True, location=e.location)
    return Event(summary=e.summary, start=e.start.isoformat(timespec="minutes"),
                 end=e.end.isoformat(timespec="minutes"), all_day=False, location=e.location)


class CalendarEvents(WebTool):
    """List calendar events between two times (default: the rest of today)."""

    name = "calendar_events"
    informational = True
    Params = Params
    Result = Result
    Settings = Settings
    service = "ics"
    caldav_name: ClassVar[str] = "caldav"
    examples = (
        'what does my schedule look like today|start=today',
        'how busy am I tomorrow|start=tomorrow',
        "what's on my calendar today|start=today",
        'do I have any appointments tomorrow|start=tomorrow',
        'what meetings do I have today|start=today',
        'am I free tomorrow|start=tomorrow',
        "what's my schedule for today|start=today",
        'anything planned for tomorrow|start=tomorrow',
        'read my agenda',
        'what events do I have on <2026-06-01>',
    )
    sentences = (
        "what is on my (calendar|schedule|agenda) [today]|start=now",
        "what is on my (calendar|schedule|agenda) tomorrow|start=tomorrow",
        "(what do i have|do i have anything) [planned] today|start=now",
        "(what do i have|do i have anything) [planned] tomorrow|start=tomorrow",
        "(show|list|read) [my] (events|appointments) (from|between) {start} (to|and|until) {end}",
        "(show|list|read) [my] (events|appointments) (on|for) {start}",
    )

    def providers(self) -> dict[str, Callable[[Any, ToolEnv], BaseModel]]:
        return {**super().providers(), self.caldav_name: self.caldav}

    def online(self, params: Params, env: ToolEnv) -> Result:
        """GET an ICS export and expand it over the window."""
        tz = env.tz()
        start, end = window(params, env.now(), tz)
        url, headers = credentials(env)
        resp = env.http().get(url, headers={"Accept": "text/calendar, */*;q=0.5", **headers})
        try:
            found = events_between(resp.body, start, end, tz, limit=_limit(env))
        except IcsError as exc:
            raise SkillFailure(ResultCode.FAILED, f"{resp.url} is not a usable calendar: {exc}", reason="bad_body") from None
        return _result(env, start, end, found)

    def caldav(self, params: Params, env: ToolEnv) -> Result:
        """A calendar-query REPORT for the window, then the same expansion as for ICS."""
        tz = env.tz()
        start, end = window(params, env.now(), tz)
        url, headers = credentials(env)
        # A collection's URL ends with "/" (the settings drop it); some servers answer 301 without it.
        objects = caldav_objects(env, url if url.endswith("/") else url + "/", start, end, headers)
        found: list[CalendarEvent] = []
        unreadable: list[str] = []
        for href, body in objects:
            try:
                found.extend(events_between(body, start, end, tz, limit=_limit(env)))
            except IcsError as exc:
                unreadable.append(f"{href}: {exc}")
        found.sort(key=lambda e: (e.start, e.summary))
        result = _result(env, start, end, found)
        if unreadable:  # a partial answer is not an OK: say what is missing, keep what was read
            raise SkillFailure(ResultCode.FAILED, f"{len(unreadable)} of {len(objects)} calendar entries could not "
                               f"be read ({unreadable[0]}); {self.result_message(result)}", reason="partial",
                               unreadable=unreadable[:10], **result.model_dump(mode="json"))
        return result

    def offline(self, params: Params, env: ToolEnv) -> Result:
        tz = env.tz()
        start, end = window(params, env.now(), tz)
        return _result(env, start, end, offline_events(env.data("calendar"), start, end, tz))

    def result_message(self, result: Result) -> str:
        return spoken_agenda(result)


def _limit(env: ToolEnv) -> int:
    """One more than is shown, so a cut list is known to be cut."""
    return env.settings.max_events + 1  # type: ignore[attr-defined]


def _result(env: ToolEnv, start: datetime, end: datetime, found: list[CalendarEvent]) -> Result:
    s: Settings = env.settings  # type: ignore[assignment]
    return Result(start=start.isoformat(timespec="minutes"), end=end.isoformat(timespec="minutes"),
                  events=[_event(e) for e in found[: s.max_events]], truncated=len(found) > s.max_events)


def caldav_objects(env: ToolEnv, url: str, start: datetime, end: datetime,
                   headers: dict[str, str]) -> list[tuple[str, bytes]]:
    """(href, iCalendar body) of each object the server matched; its errors as results."""
    if importlib.util.find_spec("caldav") is None:  # the optional extra; query_calendar imports it
        raise SkillFailure(ResultCode.UNAVAILABLE, str(MissingExtraError("caldav", "omniact-web-tools", "caldav")),
                           reason="config")
    try:
        return query_calendar(env.http(), url, start, end, headers)
    except SkillFailure:
        raise
    except Exception as exc:  # caldav's own errors: a reply it could not use
        raise SkillFailure(ResultCode.FAILED, f"{redact(url)} did not answer the CalDAV calendar-query usably "
                           f"({type(exc).__name__}: {str(exc)[:160]})", reason="bad_body") from None


def offline_events(data: dict[str, Any], start: datetime, end: datetime, tz: tzinfo) -> list[CalendarEvent]:
    """Weekly templates expanded over the window, plus dated one-off events."""
    out: list[CalendarEvent] = []
    day = start.astimezone(tz).date() - timedelta(days=1)
    last = end.astimezone(tz).date()
    while day <= last:
        for r in data.get("recurring", []):
            if day.weekday() in r["weekdays"]:
                hh, mm = (int(x) for x in r["time"].split(":"))
                s = datetime.combine(day, time(hh, mm), tzinfo=tz)
                out.append(CalendarEvent(r["summary"], s, s + timedelta(minutes=r["duration_min"]), False,
                                         r.get("location")))
        day += timedelta(days=1)
    for e in data.get("events", []):
        all_day = len(e["start"]) == 10
        s = datetime.fromisoformat(e["start"])
        f = datetime.fromisoformat(e["end"])
        s = s if s.tzinfo else s.replace(tzinfo=tz)
        f = f if f.tzinfo else f.replace(tzinfo=tz)
        out.append(CalendarEvent(e["summary"], s, f, all_day, e.get("location")))
    hits = [e for e in out if e.start < end and e.end > start]
    hits.sort(key=lambda e: (e.start, e.summary))
    return hits


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(CalendarEvents())
