"""``current_time(timezone)``: the time now in a time zone, computed locally
from the time-zone database (zoneinfo); the zone may be an IANA name or a city
the offline places know. No network; the ``offline`` and ``local`` providers
are the same code."""

from __future__ import annotations

import difflib
from datetime import date, datetime
from typing import Any, Callable, Optional
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError, available_timezones

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool
from ..offline import best_match, normalize
from ..spoken import spoken_day


class Params(SkillParams):
    timezone: Optional[str] = Field(default=None, max_length=64,
                                    description="IANA zone (Asia/Tokyo) or a city; empty: the local time.")


class Result(ResultModel):
    timezone: str
    iso: str
    date: str
    time: str
    weekday: str
    utc_offset: str
    unix: int


def _zone(name: str, env: ToolEnv) -> ZoneInfo:
    text = name.strip()
    try:
        if "/" in text or text.upper() in ("UTC", "GMT"):
            return ZoneInfo(text if "/" in text else "UTC")
    except (ZoneInfoNotFoundError, ValueError):
        pass
    places = {p["name"]: p for p in env.data("places")["places"]}
    key = best_match(text, {n: p.get("aliases", []) for n, p in places.items()})
    if key is not None:
        return ZoneInfo(places[key]["timezone"])
    zones = sorted(available_timezones())
    by_city = {normalize(z.rsplit("/", 1)[-1]): z for z in zones}
    if normalize(text) in by_city:  # "Lisbon" -> Europe/Lisbon
        return ZoneInfo(by_city[normalize(text)])
    near = difflib.get_close_matches(text, zones, n=3, cutoff=0.5) or \
        [by_city[c] for c in difflib.get_close_matches(normalize(text), list(by_city), n=3, cutoff=0.6)]
    hint = f"; did you mean {', '.join(near)}?" if near else " (use an IANA name such as Europe/Berlin)"
    raise SkillFailure(ResultCode.NOT_FOUND, f"unknown time zone {name!r}{hint}", reason="not_found")


def _offset(now: datetime) -> str:
    off = now.utcoffset()
    minutes = int(off.total_seconds() // 60) if off is not None else 0
    sign = "+" if minutes >= 0 else "-"
    return f"{sign}{abs(minutes) // 60:02d}:{abs(minutes) % 60:02d}"


class CurrentTime(WebTool):
    """The current date and time, locally or in another time zone or city."""

    name = "current_time"
    informational = True
    Params = Params
    Result = Result
    service = "local"
    examples = (
        'what time is it',
        "what's the time right now",
        'tell me the time',
        'what time is it in <Tokyo>',
        'current time in <London>',
        "what's today's date",
        'what day is it today',
    )
    sentences = (
        "(what time is it|what is the time|tell me the time) [now]",
        "(what time is it|what is the time) in {timezone}",
        "(what is|what's) [the] (date|day) today",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        return self.offline(params, env)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        if params.timezone and params.timezone.strip():
            zone = _zone(params.timezone, env)
            now = env.now().astimezone(zone)
            label = zone.key
        else:
            now = env.now()
            label = env.general.timezone or (now.tzname() or "local")
        return Result(timezone=label, iso=now.isoformat(timespec="seconds"), date=now.date().isoformat(),
                      time=now.strftime("%H:%M"), weekday=now.strftime("%A"), utc_offset=_offset(now),
                      unix=int(now.timestamp()))

    def result_message(self, result: Result) -> str:
        place = result.timezone.rsplit("/", 1)[-1].replace("_", " ")
        return f"It is {result.time} on {spoken_day(date.fromisoformat(result.date))} in {place}."


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(CurrentTime())
