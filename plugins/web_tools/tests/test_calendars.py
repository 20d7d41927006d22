"""calendar_events against a household calendar shaped like a Nextcloud export
(VTIMEZONEs, a daily series since 2019, a weekday series with a moved and a
cancelled occurrence and EXDATEs, MONTHLY;BYDAY=2MO, a UTC and a New York
event, an all-day and a cancelled event): as an ICS URL, and in a real Radicale
through CalDAV calendar-query with Basic and bearer auth. The expected answer
is the one worked out by hand for the issue (25 occurrences in two weeks)."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import Any, Iterator
from zoneinfo import ZoneInfo

import pytest
from pytest_httpserver import HTTPServer

from omniact_sdk.actions import ResultCode

HOUSEHOLD = (Path(__file__).parent / "data" / "household.ics").read_bytes()
TWO_WEEKS = {"start": "2026-12-14", "end": "2026-12-27"}
LIMITS: dict[str, Any] = {"timeout_s": 5, "retries": 0}

# Everything but the daily medicine in 14-27 December, Europe/Berlin.
EXPECTED_OTHER = [
    ("2026-12-14T09:30+01:00", "Team stand-up"),
    ("2026-12-14T19:00+01:00", "Book club"),  # the second Monday
    ("2026-12-15T11:00+01:00", "Team stand-up (moved)"),  # moved from 09:30, shown once
    ("2026-12-16T09:30+01:00", "Team stand-up"),
    ("2026-12-16T14:00+01:00", "Call with the plumber"),  # 13:00Z
    # 17th: the stand-up is cancelled; 18th: the office party is cancelled
    ("2026-12-18T09:30+01:00", "Team stand-up"),
    ("2026-12-19", "Christmas market"),
    ("2026-12-20T18:00+01:00", "Call Aunt May"),  # 12:00 in New York
    ("2026-12-21T09:30+01:00", "Team stand-up"),
    ("2026-12-22T09:30+01:00", "Team stand-up"),
    ("2026-12-23T09:30+01:00", "Team stand-up"),  # 24th/25th: EXDATE
]


def _check_two_weeks(data: dict[str, Any]) -> None:
    events = [(e["start"], e["summary"]) for e in data["events"]]
    medicine = [s for s, name in events if name == "Take morning medicine"]
    assert medicine == [f"2026-12-{d}T08:00+01:00" for d in range(14, 28)]  # the 2019 series still runs
    assert [e for e in events if e[1] != "Take morning medicine"] == EXPECTED_OTHER
    assert len(events) == 25


# -- the ICS module itself ---------------------------------------------------------

def test_expansion_matches_the_hand_worked_answer() -> None:
    from omniact_web_tools.ics import events_between

    tz = ZoneInfo("Europe/Berlin")
    found = events_between(HOUSEHOLD, datetime(2026, 12, 14, tzinfo=tz), datetime(2026, 12, 28, tzinfo=tz), tz)
    assert len(found) == 25
    assert all(e.start.tzinfo is tz for e in found)


def test_monthly_second_monday_and_a_window_years_after_dtstart() -> None:
    from omniact_web_tools.ics import events_between

    tz = ZoneInfo("Europe/Berlin")
    club = [e.start.date().isoformat() for e in events_between(
        HOUSEHOLD, datetime(2026, 9, 1, tzinfo=tz), datetime(2027, 1, 1, tzinfo=tz), tz) if e.summary == "Book club"]
    assert club == ["2026-09-14", "2026-10-12", "2026-11-09", "2026-12-14"]
    late = events_between(HOUSEHOLD, datetime(2031, 6, 1, tzinfo=tz), datetime(2031, 6, 2, tzinfo=tz), tz)
    assert [(e.summary, e.start.hour) for e in late if "medicine" in e.summary] == [("Take morning medicine", 8)]


def test_times_are_in_the_deployment_zone() -> None:
    from omniact_web_tools.ics import events_between

    tokyo = ZoneInfo("Asia/Tokyo")
    found = events_between(HOUSEHOLD, datetime(2026, 12, 16, 20, tzinfo=tokyo), datetime(2026, 12, 17, 2, tzinfo=tokyo),
                           tokyo)
    assert [(e.summary, e.start.isoformat()) for e in found] == [("Call with the plumber", "2026-12-16T22:00:00+09:00")]


def test_not_a_calendar_is_an_error() -> None:
    from omniact_web_tools.ics import IcsError, events_between

    tz = ZoneInfo("UTC")
    with pytest.raises(IcsError):
        events_between(b"<html>login</html>", datetime(2026, 1, 1, tzinfo=tz), datetime(2026, 1, 2, tzinfo=tz), tz)


# -- the tool, from an ICS URL ----------------------------------------------------

def test_ics_url_two_weeks(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/cal.ics").respond_with_data(HOUSEHOLD, content_type="text/calendar")
    r = call("calendar_events", TWO_WEEKS, {"provider": "http", **LIMITS,
                                            "calendar_events": {"base_url": httpserver.url_for("/cal.ics")}})
    assert r.code is ResultCode.OK, r.message
    _check_two_weeks(r.data)
    assert r.message.startswith("Between Monday 14 December and Sunday 27 December you have 25 events: ")


def test_spoken_agenda_of_one_day(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/cal.ics").respond_with_data(HOUSEHOLD, content_type="text/calendar")
    r = call("calendar_events", {"start": "2026-12-16", "end": None},
             {"provider": "http", **LIMITS, "calendar_events": {"base_url": httpserver.url_for("/cal.ics")}})
    assert r.message == ("On Wednesday 16 December you have 3 events: Take morning medicine at 08:00, "
                         "Team stand-up at 09:30 and Call with the plumber at 14:00.")
    assert r.data["answer"] == r.message


# -- the tool against a real Radicale ------------------------------------------------

@pytest.fixture(scope="module")
def radicale(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    pytest.importorskip("radicale", reason="Radicale is installed by the web_tools 'test' extra")
    pytest.importorskip("caldav", reason="caldav is installed by the web_tools 'caldav' extra")
    from omniact_web_tools.testing.radicale import running, upload

    folder = tmp_path_factory.mktemp("radicale")
    for server in running(folder):
        upload(server, "household", HOUSEHOLD)
        yield server


def _dav(server: Any, **own: Any) -> dict[str, Any]:
    return {"provider": "http", **LIMITS, "calendar_events": {"provider": "caldav", **own}}


def test_caldav_basic_auth(radicale, call, monkeypatch: pytest.MonkeyPatch) -> None:
    from omniact_web_tools.testing.radicale import PASSWORD, USER

    monkeypatch.setenv("CAL_PASSWORD", PASSWORD)
    r = call("calendar_events", TWO_WEEKS, _dav(radicale, base_url=radicale.calendar_url("household"),
                                                username=USER, api_key_env="CAL_PASSWORD"))
    assert (r.code, r.data["provider"]) == (ResultCode.OK, "caldav"), r.message
    _check_two_weeks(r.data)
    assert PASSWORD not in r.model_dump_json()


def test_caldav_credentials_in_the_url(radicale, call) -> None:
    from omniact_web_tools.testing.radicale import PASSWORD, USER

    url = radicale.calendar_url("household").replace("http://", f"http://{USER}:{PASSWORD}@")
    r = call("calendar_events", {"start": "2026-12-15", "end": None}, _dav(radicale, base_url=url))
    assert r.code is ResultCode.OK, r.message
    assert [e["summary"] for e in r.data["events"]] == ["Take morning medicine", "Team stand-up (moved)"]
    assert PASSWORD not in r.model_dump_json()


def test_caldav_wrong_or_missing_password_is_rejected(radicale, call) -> None:
    from omniact_web_tools.testing.radicale import USER

    r = call("calendar_events", TWO_WEEKS, _dav(radicale, base_url=radicale.calendar_url("household"),
                                                username=USER, api_key="not-the-password"))
    assert (r.code, r.data["reason"]) == (ResultCode.REJECTED, "auth"), r.message
    r = call("calendar_events", TWO_WEEKS, _dav(radicale, base_url=radicale.calendar_url("household")))
    assert (r.code, r.data["reason"]) == (ResultCode.REJECTED, "auth"), r.message


def test_caldav_bearer_token_through_a_gateway(radicale, call, monkeypatch: pytest.MonkeyPatch) -> None:
    from omniact_web_tools.testing.radicale import TOKEN

    monkeypatch.setenv("CAL_TOKEN", TOKEN)
    r = call("calendar_events", TWO_WEEKS, _dav(radicale, base_url=radicale.calendar_url("household", via_gateway=True),
                                                api_key_env="CAL_TOKEN"))
    assert r.code is ResultCode.OK, r.message
    _check_two_weeks(r.data)


def test_ics_export_of_radicale_with_basic_auth(radicale, call) -> None:
    from omniact_web_tools.testing.radicale import PASSWORD, USER

    r = call("calendar_events", TWO_WEEKS, {"provider": "http", **LIMITS, "calendar_events": {
        "base_url": radicale.calendar_url("household"), "username": USER, "api_key": PASSWORD}})
    assert (r.code, r.data["provider"]) == (ResultCode.OK, "ics"), r.message
    _check_two_weeks(r.data)


def test_caldav_unknown_collection_is_not_found(radicale, call) -> None:
    from omniact_web_tools.testing.radicale import PASSWORD, USER

    r = call("calendar_events", TWO_WEEKS, _dav(radicale, base_url=radicale.calendar_url("nope"), username=USER,
                                                api_key=PASSWORD))
    assert r.code in (ResultCode.NOT_FOUND, ResultCode.FAILED), r.message
    assert r.code is not ResultCode.OK


def test_a_dense_series_is_cut_at_max_events_and_says_so(httpserver: HTTPServer, call) -> None:
    minutely = "\r\n".join(["BEGIN:VCALENDAR", "VERSION:2.0", "PRODID:-//t//EN", "BEGIN:VEVENT", "UID:m",
                            "DTSTAMP:20261201T000000Z", "DTSTART:20261213T000000Z", "SUMMARY:Sensor tick",
                            "RRULE:FREQ=MINUTELY", "END:VEVENT", "END:VCALENDAR", ""])
    httpserver.expect_request("/cal.ics").respond_with_data(minutely, content_type="text/calendar")
    r = call("calendar_events", {"start": "2026-12-13", "end": "2027-02-12"}, {"provider": "http", **LIMITS,
             "calendar_events": {"base_url": httpserver.url_for("/cal.ics"), "max_events": 5}})
    assert r.code is ResultCode.OK and r.data["truncated"] is True
    assert [e["start"] for e in r.data["events"]] == [f"2026-12-13T01:0{m}+01:00" for m in range(5)]
    assert "at least 5 events" in r.message


def _multistatus(bodies: list[str]) -> str:
    parts = "".join(
        f"<D:response><D:href>/alice/household/{i}.ics</D:href><D:propstat><D:prop>"
        f"<D:getetag>\"{i}\"</D:getetag><C:calendar-data>{body}</C:calendar-data>"
        "</D:prop><D:status>HTTP/1.1 200 OK</D:status></D:propstat></D:response>" for i, body in enumerate(bodies))
    return ('<?xml version="1.0" encoding="utf-8"?><D:multistatus xmlns:D="DAV:" '
            f'xmlns:C="urn:ietf:params:xml:ns:caldav">{parts}</D:multistatus>')


def test_caldav_partial_answer_is_failed_with_what_was_read(httpserver: HTTPServer, call) -> None:
    pytest.importorskip("caldav")
    good = ("BEGIN:VCALENDAR\nVERSION:2.0\nPRODID:-//t//EN\nBEGIN:VEVENT\nUID:a\nDTSTAMP:20261201T000000Z\n"
            "DTSTART:20261215T100000Z\nDTEND:20261215T110000Z\nSUMMARY:Plumber\nEND:VEVENT\nEND:VCALENDAR\n")
    broken = ("BEGIN:VCALENDAR\nVERSION:2.0\nPRODID:-//t//EN\nBEGIN:VEVENT\nUID:b\nDTSTART:20261215T100000Z\n"
              "RRULE:FREQ=SOMETIMES\nSUMMARY:Broken\nEND:VEVENT\nEND:VCALENDAR\n")
    httpserver.expect_request("/alice/household/", method="REPORT").respond_with_data(
        _multistatus([good, broken]), status=207, content_type="application/xml; charset=utf-8")
    r = call("calendar_events", {"start": "2026-12-15", "end": None}, {"provider": "http", **LIMITS, "calendar_events": {
        "provider": "caldav", "base_url": httpserver.url_for("/alice/household/"), "api_key": "tok"}})
    assert (r.code, r.data["reason"]) == (ResultCode.FAILED, "partial"), r.message
    assert [e["summary"] for e in r.data["events"]] == ["Plumber"] and len(r.data["unreadable"]) == 1
    req = httpserver.log[0][0]
    assert (req.headers["Depth"], req.headers["Authorization"]) == ("1", "Bearer tok")
    assert b"time-range" in req.get_data() and b"calendar-query" in req.get_data()


def test_caldav_server_error_is_unavailable(httpserver: HTTPServer, call) -> None:
    pytest.importorskip("caldav")
    httpserver.expect_request("/alice/household/", method="REPORT").respond_with_data("oops", status=503)
    r = call("calendar_events", {"start": "2026-12-15", "end": None}, {"provider": "http", **LIMITS, "calendar_events": {
        "provider": "caldav", "base_url": httpserver.url_for("/alice/household/")}})
    assert (r.code, r.data["reason"]) == (ResultCode.UNAVAILABLE, "http_status"), r.message
