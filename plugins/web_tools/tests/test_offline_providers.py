"""Every offline provider: deterministic answers from the shipped data, the
same result shape and error codes as the real providers."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from pydantic import ValidationError

from omniact_sdk.actions import ResultCode
from omniact_sdk.skills import SkillContext


def test_l3_rain_question_gets_a_yes_or_no(call) -> None:
    r = call("query_weather_api", {"location": None, "query": "Check whether it is going to rain today"})
    assert r.code is ResultCode.OK and r.data["provider"] == "offline"
    d = r.data
    assert d["location"] == "Berlin" and d["date"] == "2026-12-13"
    # Deterministic for the date: this Berlin December morning is a snowy one.
    assert (d["will_rain"], d["precipitation_probability"], d["summary"]) == (True, 92, "snow")
    assert d["answer"] == "Yes, snow is likely in Berlin today (92% chance of precipitation): snow."
    assert d["current_temperature_c"] is not None
    again = call("query_weather_api", {"location": "home", "query": "rain today?"})
    assert again.data == d  # deterministic for a given date


def test_offline_weather_varies_by_day_and_follows_the_climate(call) -> None:
    wet = []
    for day in range(1, 31):
        when = f"2026-06-{day:02d}T08:00:00+00:00"
        sf = call("query_weather_api", {"location": "San Francisco", "query": "today"}, {"fixed_now": when})
        wet.append(sf.data["will_rain"])
        assert sf.data["precipitation_probability"] == call(
            "query_weather_api", {"location": "sf", "query": None}, {"fixed_now": when}).data["precipitation_probability"]
    assert sum(wet) <= 5  # San Francisco summers are dry
    london = [call("query_weather_api", {"location": "London", "query": None},
                   {"fixed_now": f"2026-11-{d:02d}T08:00:00+00:00"}).data["will_rain"] for d in range(1, 31)]
    assert 8 <= sum(london) <= 26


@pytest.mark.parametrize("query, day", [("tomorrow", "2026-12-14"), ("the day after tomorrow", "2026-12-15"),
                                        ("on Friday", "2026-12-18"), ("2026-12-20", "2026-12-20")])
def test_weather_day_from_the_question(call, query: str, day: str) -> None:
    r = call("query_weather_api", {"location": "Tokyo", "query": query})
    assert r.code is ResultCode.OK and r.data["date"] == day and r.data["current_temperature_c"] is None


def test_weather_errors(call) -> None:
    assert call("query_weather_api", {"location": "Atlantis", "query": None}).code is ResultCode.NOT_FOUND
    r = call("query_weather_api", {"location": "Berlin", "query": "2027-03-01"})
    assert (r.code, r.data["reason"]) == (ResultCode.INVALID, "bad_date")


def test_checklist_dishes_steps(call) -> None:
    r = call("get_checklist", {"name": "Organizing the dishes"})
    assert r.code is ResultCode.OK
    steps = [i["text"] for i in r.data["items"]]
    assert "Put the bowls into the basket" in steps and r.data["remaining"] == len(steps)
    assert call("get_checklist", {"name": "the simple steps for organizing dishes"}).data["name"] == "organizing the dishes"
    r = call("get_checklist", {"name": "launch the rocket"})
    assert r.code is ResultCode.NOT_FOUND and "organizing the dishes" in r.message


def test_delivery(call) -> None:
    r = call("delivery_status", {"tracking_number": "lx123456789cn"})
    assert r.code is ResultCode.OK and r.data["delivered"] and r.data["events"][0]["message"].startswith("Delivered")
    assert call("delivery_status", {"tracking_number": "ZZ000"}).code is ResultCode.NOT_FOUND


def test_delivery_number_is_validated(registry) -> None:
    with pytest.raises(ValidationError):
        registry.get("delivery_status").Params.model_validate({"tracking_number": "../../admin"})


def test_calendar_today_and_a_given_day(call) -> None:
    r = call("calendar_events", {"start": None, "end": None})  # now (09:15, a Sunday) to midnight
    assert [e["summary"] for e in r.data["events"]] == ["Call grandma"]
    r = call("calendar_events", {"start": "2026-12-15", "end": "2026-12-15"})
    assert [e["summary"] for e in r.data["events"]] == [
        "Take morning medicine", "Team stand-up (video call)", "Dentist appointment", "Yoga class"]
    assert r.data["events"][2]["start"] == "2026-12-15T14:00+01:00"
    r = call("calendar_events", {"start": "2027-01-01", "end": None})
    assert any(e["all_day"] and e["summary"] == "New Year's Day" for e in r.data["events"])


def test_calendar_bad_windows(call, registry) -> None:
    r = call("calendar_events", {"start": "2026-12-15T10:00", "end": "2026-12-15T09:00"})
    assert (r.code, r.data["reason"]) == (ResultCode.INVALID, "bad_window")
    r = call("calendar_events", {"start": "2026-01-01", "end": "2026-12-31"})
    assert r.code is ResultCode.INVALID
    with pytest.raises(ValidationError, match="ISO date"):
        registry.get("calendar_events").Params.model_validate({"start": "next blue moon", "end": None})


def test_shopping_list_state_lives_per_deployment(call) -> None:
    ctx = SkillContext()
    assert [e["name"] for e in call("shopping_list", {"action": "list", "item": None}, ctx=ctx).data["items"]] == [
        "Milk", "Eggs", "Dish soap"]
    call("shopping_list", {"action": "add", "item": "bananas"}, ctx=ctx)
    call("shopping_list", {"action": "add", "item": "milk"}, ctx=ctx)
    r = call("shopping_list", {"action": "remove", "item": "dish soap"}, ctx=ctx)
    assert r.data["items"] == [{"name": "Milk", "amount": 3, "done": False}, {"name": "Eggs", "amount": 12, "done": False},
                               {"name": "bananas", "amount": 1, "done": False}]
    assert call("shopping_list", {"action": "remove", "item": "caviar"}, ctx=ctx).code is ResultCode.NOT_FOUND
    fresh = call("shopping_list", {"action": "list", "item": None})  # another deployment starts from the data
    assert len(fresh.data["items"]) == 3


def test_shopping_add_needs_an_item(registry) -> None:
    with pytest.raises(ValidationError, match="needs an item"):
        registry.get("shopping_list").Params.model_validate({"action": "add", "item": None})


def test_home_state(call) -> None:
    r = call("home_state", {"entity_id": "light.living_room"})
    assert (r.code, r.data["state"], r.data["attributes"]["brightness"]) == (ResultCode.OK, "on", 153)
    assert call("home_state", {"entity_id": "entrance light"}).data["entity_id"] == "light.entrance"
    assert call("home_state", {"entity_id": "sensor.water_heater_temperature"}).code is ResultCode.UNAVAILABLE
    assert call("home_state", {"entity_id": "light.garage"}).code is ResultCode.NOT_FOUND


def test_notifications_go_to_the_outbox(call) -> None:
    ctx = SkillContext()
    a = call("send_notification", {"message": "Umbrella is at the entrance", "topic": None}, ctx=ctx)
    b = call("send_notification", {"message": "Umbrella is at the entrance", "topic": "family"}, ctx=ctx)
    assert (a.code, a.data["topic"], a.data["channel"]) == (ResultCode.OK, "omniact", "outbox")
    assert a.data["id"] != b.data["id"] and a.data["time"] == "2026-12-13T09:15:00+01:00"
    outbox = ctx.resources["web_tools.send_notification.outbox"]
    assert [m["topic"] for m in outbox.sent] == ["omniact", "family"]


def test_news(call) -> None:
    r = call("news_headlines", {"feed": None})
    assert r.data["feed"] == "world" and len(r.data["headlines"]) == 3
    assert call("news_headlines", {"feed": "Tech"}).data["feed"] == "tech"
    assert call("news_headlines", {"feed": "sports"}).code is ResultCode.NOT_FOUND


def test_encyclopedia_and_geocode(call) -> None:
    r = call("encyclopedia_summary", {"title": "umbrellas"})
    assert r.code is ResultCode.OK and r.data["title"] == "Umbrella" and "rain" in r.data["extract"]
    assert call("encyclopedia_summary", {"title": "Quantum gravity"}).code is ResultCode.NOT_FOUND
    g = call("geocode", {"query": "Berlin Hauptbahnhof"})
    assert g.data["places"][0]["name"] == "Central Station" and g.data["places"][0]["latitude"] == 52.5251
    assert call("geocode", {"query": "Nowhere at all"}).code is ResultCode.NOT_FOUND


@pytest.mark.parametrize("zone, expect", [
    ("Asia/Tokyo", ("Asia/Tokyo", "17:15", "+09:00")),
    ("Tokyo", ("Asia/Tokyo", "17:15", "+09:00")),
    ("Lisbon", ("Europe/Lisbon", "08:15", "+00:00")),
    ("UTC", ("UTC", "08:15", "+00:00")),
    (None, ("Europe/Berlin", "09:15", "+01:00")),
])
def test_current_time(call, zone, expect) -> None:
    r = call("current_time", {"timezone": zone})
    assert r.code is ResultCode.OK and (r.data["timezone"], r.data["time"], r.data["utc_offset"]) == expect
    assert r.data["weekday"] == "Sunday"


def test_current_time_follows_daylight_saving(call) -> None:
    summer = call("current_time", {"timezone": "New York"}, {"fixed_now": "2026-07-01T12:00:00+00:00"})
    winter = call("current_time", {"timezone": "New York"}, {"fixed_now": "2026-12-01T12:00:00+00:00"})
    assert (summer.data["utc_offset"], winter.data["utc_offset"]) == ("-04:00", "-05:00")
    r = call("current_time", {"timezone": "Europe/Berln"})
    assert r.code is ResultCode.NOT_FOUND and "Europe/Berlin" in r.message


def test_current_time_uses_the_real_clock_by_default(call) -> None:
    import time

    r = call("current_time", {"timezone": "UTC"}, {"fixed_now": None})
    assert abs(r.data["unix"] - time.time()) < 5


def test_offline_web_search_finds_the_dishes_steps(call) -> None:
    r = call("web_search", {"url": None, "query": "simple steps for organizing the dishes"})
    assert r.data["hits"][0]["url"] == "offline://checklists/organizing-the-dishes"
    site = call("web_search", {"url": "https://kitchen.example.org", "query": "dishes"})
    assert [h["url"] for h in site.data["hits"]] == ["https://kitchen.example.org/dish-rack"]


def test_data_dir_replaces_shipped_files(call, tmp_path: Path) -> None:
    (tmp_path / "checklists.json").write_text(json.dumps(
        {"checklists": [{"name": "feeding the cat", "items": ["Fill the bowl", "Fresh water"]}]}))
    settings = {"data_dir": str(tmp_path)}
    r = call("get_checklist", {"name": "feeding the cat"}, settings)
    assert [i["text"] for i in r.data["items"]] == ["Fill the bowl", "Fresh water"]
    assert call("get_checklist", {"name": "organizing the dishes"}, settings).code is ResultCode.NOT_FOUND
    assert call("news_headlines", {"feed": None}, settings).code is ResultCode.OK  # other files still shipped
