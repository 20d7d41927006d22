"""Every tool's real provider against a loopback HTTP server that answers the
way the real service does (SearXNG, Open-Meteo, Vikunja, AfterShip, ICS, Grocy,
Home Assistant, ntfy, RSS/Atom, Wikipedia REST, Nominatim): one success case
each, then the same failure matrix for all (timeout, 500, oversize, bad body,
redirect to a host that is not configured)."""

from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import pytest
from pytest_httpserver import HTTPServer
from werkzeug import Request, Response

from omniact_sdk.actions import ResultCode, SkillResult

# Small limits keep the failure tests fast.
HTTP_LIMITS: dict[str, Any] = {"timeout_s": 0.3, "connect_timeout_s": 0.5, "retries": 1, "backoff_s": 0.01,
                               "max_bytes": 4096}
SECRET = "s3cret-token-value"

# -- responses shaped like the real services' --------------------------------

SEARXNG = {
    "query": "umbrella site:en.wikipedia.org", "number_of_results": 0,
    "results": [
        {"url": "https://en.wikipedia.org/wiki/Umbrella", "title": "Umbrella - Wikipedia",
         "content": "An umbrella or parasol is a folding canopy supported by wooden or metal ribs.",
         "engine": "wikipedia", "parsed_url": ["https", "en.wikipedia.org", "/wiki/Umbrella", "", "", ""],
         "template": "default.html", "engines": ["wikipedia", "duckduckgo"], "positions": [1, 2], "score": 4.0,
         "category": "general"},
        {"url": "https://shop.example.com/umbrellas", "title": "Buy umbrellas", "content": "Shop now",
         "engine": "duckduckgo", "score": 1.0, "category": "general"},
    ],
    "answers": [], "corrections": [], "infoboxes": [], "suggestions": ["umbrella stand"], "unresponsive_engines": [],
}
OPEN_METEO_GEO = {"results": [{"id": 2950159, "name": "Berlin", "latitude": 52.52437, "longitude": 13.41053,
                               "elevation": 74.0, "feature_code": "PPLC", "country_code": "DE",
                               "timezone": "Europe/Berlin", "population": 3426354, "country": "Germany",
                               "admin1": "Land Berlin"}], "generationtime_ms": 0.61}
OPEN_METEO_FORECAST = {
    "latitude": 52.52, "longitude": 13.419998, "generationtime_ms": 0.05, "utc_offset_seconds": 3600,
    "timezone": "Europe/Berlin", "timezone_abbreviation": "CET", "elevation": 38.0,
    "current_units": {"time": "iso8601", "interval": "seconds", "temperature_2m": "°C", "weather_code": "wmo code"},
    "current": {"time": "2026-12-13T09:15", "interval": 900, "temperature_2m": 4.2, "weather_code": 61},
    "daily_units": {"time": "iso8601", "weather_code": "wmo code", "temperature_2m_max": "°C",
                    "temperature_2m_min": "°C", "precipitation_sum": "mm", "precipitation_probability_max": "%"},
    "daily": {"time": ["2026-12-13"], "weather_code": [63], "temperature_2m_max": [6.1],
              "temperature_2m_min": [2.3], "precipitation_sum": [5.4], "precipitation_probability_max": [85]},
}
VIKUNJA_PROJECTS = [
    {"id": 4, "title": "Groceries", "description": "", "is_archived": False, "views": []},
    {"id": 3, "title": "Organizing the dishes", "description": "", "identifier": "", "hex_color": "",
     "parent_project_id": 0, "is_archived": False,
     "views": [{"id": 9, "title": "List", "project_id": 3, "view_kind": "list", "position": 100},
               {"id": 10, "title": "Kanban", "project_id": 3, "view_kind": "kanban", "position": 200}],
     "created": "2026-11-01T10:00:00Z", "updated": "2026-11-01T10:00:00Z"},
]
VIKUNJA_TASKS = [
    {"id": 22, "title": "Put the bowls into the basket", "description": "", "done": False, "position": 65536,
     "index": 2, "project_id": 3, "priority": 0, "labels": None},
    {"id": 21, "title": "Scrape leftovers into the bin", "description": "", "done": True, "position": 0,
     "index": 1, "project_id": 3, "priority": 0, "labels": None},
]
AFTERSHIP = {"meta": {"code": 200, "message": "OK", "type": "OK"}, "data": {
    "pagination": {"total": 1, "next_cursor": None, "has_next_page": False},
    "trackings": [{"id": "k5lh7dy7vvqeck71p5loe011", "tracking_number": "1Z999AA10123456784", "slug": "ups",
                   "tag": "OutForDelivery", "subtag": "OutForDelivery_001", "subtag_message": "Out for Delivery",
                   "courier_estimated_delivery_date": {"estimated_delivery_date": "2026-12-13",
                                                       "estimated_delivery_date_min": None,
                                                       "estimated_delivery_date_max": None},
                   "checkpoints": [
                       {"checkpoint_time": "2026-12-12T18:00:00+01:00", "location": "Leipzig, DE",
                        "message": "Departed from facility", "tag": "InTransit"},
                       {"checkpoint_time": "2026-12-13T07:10:00+01:00", "city": "Berlin",
                        "message": "Out for delivery", "tag": "OutForDelivery"}]}]}}
ICS = "\r\n".join([
    "BEGIN:VCALENDAR", "VERSION:2.0", "PRODID:-//Nextcloud calendar//EN",
    "BEGIN:VEVENT", "UID:1", "DTSTAMP:20261201T000000Z", "SUMMARY:Dentist\\, Dr. Weber",
    "DTSTART;TZID=Europe/Berlin:20261213T140000", "DTEND;TZID=Europe/Berlin:20261213T144500",
    "LOCATION:Main Street 12", "BEGIN:VALARM", "TRIGGER:-PT15M", "SUMMARY:alarm text", "END:VALARM", "END:VEVENT",
    "BEGIN:VEVENT", "UID:2", "SUMMARY:Stand-up", "DTSTART:20261201T083000Z", "DURATION:PT15M",
    "RRULE:FREQ=WEEKLY;BYDAY=MO,WE,FR,SU;UNTIL=20261231T000000Z", "END:VEVENT",
    "BEGIN:VEVENT", "UID:3", "SUMMARY:Cancelled party", "STATUS:CANCELLED",
    "DTSTART;TZID=Europe/Berlin:20261213T200000", "END:VEVENT",
    "BEGIN:VEVENT", "UID:4", "SUMMARY:Market day", "DTSTART;VALUE=DATE:20261213", "DTEND;VALUE=DATE:20261214",
    "END:VEVENT",
    "BEGIN:VEVENT", "UID:5", "SUMMARY:Daily walk", "DTSTART;TZID=Europe/Berlin:20261210T180000",
    "DTEND;TZID=Europe/Berlin:20261210T183000", "RRULE:FREQ=DAILY;COUNT=10",
    "EXDATE;TZID=Europe/Berlin:20261213T180000", "END:VEVENT",
    "BEGIN:VEVENT", "UID:6", "SUMMARY:Long ago", "DTSTART:20250101T100000Z", "END:VEVENT",
    "END:VCALENDAR", ""])
GROCY_PRODUCTS = [{"id": 1, "name": "Milk", "location_id": 2, "qu_id_purchase": 3, "active": 1},
                  {"id": 2, "name": "Bananas", "location_id": 2, "qu_id_purchase": 1, "active": 1}]
GROCY_LIST = [
    {"id": 5, "product_id": 1, "note": None, "amount": "2", "shopping_list_id": 1, "done": "0",
     "row_created_timestamp": "2026-12-12 10:00:00"},
    {"id": 6, "product_id": None, "note": "Birthday candles", "amount": 1, "shopping_list_id": 1, "done": 0},
    {"id": 7, "product_id": 2, "note": None, "amount": 6, "shopping_list_id": 2, "done": 0},
]
HA_STATE = {"entity_id": "light.entrance", "state": "on",
            "attributes": {"friendly_name": "Entrance light", "brightness": 204, "color_mode": "brightness",
                           "supported_color_modes": ["brightness"], "supported_features": 32},
            "last_changed": "2026-12-13T08:01:02.123456+00:00", "last_reported": "2026-12-13T08:01:02.123456+00:00",
            "last_updated": "2026-12-13T08:01:02.123456+00:00",
            "context": {"id": "01JF0Q0Q0Q0Q0Q0Q0Q0Q0Q0Q0Q", "parent_id": None, "user_id": None}}
NTFY = {"id": "sPs71M8A2T", "time": 1765613700, "expires": 1765656900, "event": "message", "topic": "omniact-test",
        "message": "Umbrella found at the entrance", "title": "OmniAct", "priority": 3, "tags": ["robot"]}
RSS = """<?xml version="1.0" encoding="UTF-8"?>
<rss version="2.0" xmlns:atom="http://www.w3.org/2005/Atom"><channel>
<title>World news</title><link>https://news.example.org/</link><description>World</description>
<item><title>Storm brings heavy rain</title><link>https://news.example.org/storm</link>
<pubDate>Sun, 13 Dec 2026 06:00:00 GMT</pubDate><description><![CDATA[<p>Up to <b>30 mm</b> expected.</p>]]></description></item>
<item><title>Transit ticket agreed</title><link>https://news.example.org/ticket</link>
<pubDate>Sat, 12 Dec 2026 17:30:00 +0000</pubDate></item>
</channel></rss>"""
ATOM = """<?xml version="1.0" encoding="utf-8"?>
<feed xmlns="http://www.w3.org/2005/Atom"><title>Tech</title><id>urn:x</id><updated>2026-12-13T05:00:00Z</updated>
<entry><title>Local voice pipelines</title><link rel="alternate" href="https://tech.example.org/voice"/>
<id>urn:1</id><updated>2026-12-13T05:00:00Z</updated><summary>Runs offline.</summary></entry>
</feed>"""
WIKIPEDIA = {"type": "standard", "title": "Umbrella",
             "displaytitle": "<span class=\"mw-page-title-main\">Umbrella</span>",
             "namespace": {"id": 0, "text": ""}, "wikibase_item": "Q41607", "pageid": 31929, "lang": "en",
             "dir": "ltr", "timestamp": "2026-11-30T12:00:00Z",
             "description": "Canopy designed to protect against rain or sunlight", "description_source": "local",
             "content_urls": {"desktop": {"page": "https://en.wikipedia.org/wiki/Umbrella"},
                              "mobile": {"page": "https://en.m.wikipedia.org/wiki/Umbrella"}},
             "extract": "An umbrella or parasol is a folding canopy supported by wooden or metal ribs.",
             "extract_html": "<p>An <b>umbrella</b> or <b>parasol</b> is a folding canopy.</p>"}
NOMINATIM = [{"place_id": 88208197, "licence": "Data © OpenStreetMap contributors, ODbL 1.0.",
              "osm_type": "way", "osm_id": 5013364, "lat": "48.8582599", "lon": "2.2945006",
              "category": "man_made", "type": "tower", "place_rank": 30, "importance": 0.61,
              "addresstype": "man_made", "name": "Eiffel Tower",
              "display_name": "Eiffel Tower, 5, Avenue Anatole France, Paris, Île-de-France, 75007, France",
              "boundingbox": ["48.8574753", "48.8590453", "2.2933119", "2.2956897"]}]


# -- the cases ---------------------------------------------------------------

@dataclass
class Case:
    tool: str
    params: dict[str, Any]
    settings: Callable[[str], dict[str, Any]]  # base URL -> the tool's settings table
    routes: list[tuple[str, str, Any]]  # (method, path, JSON value or (body, content type))
    check: Callable[[SkillResult], None]
    first_method: str = "GET"
    bad_body: str = "{not json"
    headers: dict[str, str] = field(default_factory=dict)  # expected on every request


def _search(r: SkillResult) -> None:
    assert [h["url"] for h in r.data["hits"]] == ["https://en.wikipedia.org/wiki/Umbrella"]
    assert r.data["site"] == "en.wikipedia.org"


def _weather(r: SkillResult) -> None:
    d = r.data
    assert (d["location"], d["date"], d["precipitation_probability"], d["will_rain"]) == ("Berlin", "2026-12-13", 85, True)
    assert d["current_temperature_c"] == 4.2 and d["summary"] == "rain"
    assert r.message.startswith("Yes, rain is likely in Berlin today")


def _checklist(r: SkillResult) -> None:
    assert r.data["name"] == "Organizing the dishes"
    assert [(i["text"], i["done"]) for i in r.data["items"]] == [
        ("Scrape leftovers into the bin", True), ("Put the bowls into the basket", False)]
    assert r.data["remaining"] == 1


def _delivery(r: SkillResult) -> None:
    d = r.data
    assert (d["carrier"], d["status"], d["delivered"], d["expected_delivery"]) == ("ups", "OutForDelivery", False, "2026-12-13")
    assert d["events"][0] == {"time": "2026-12-13T07:10:00+01:00", "location": "Berlin", "message": "Out for delivery"}


def _calendar(r: SkillResult) -> None:
    got = [(e["summary"], e["start"]) for e in r.data["events"]]
    assert got == [("Market day", "2026-12-13"), ("Stand-up", "2026-12-13T09:30+01:00"),
                   ("Dentist, Dr. Weber", "2026-12-13T14:00+01:00")]


def _shopping(r: SkillResult) -> None:
    assert r.data["items"] == [{"name": "Milk", "amount": 2.0, "done": False},
                               {"name": "Birthday candles", "amount": 1.0, "done": False}]


def _home(r: SkillResult) -> None:
    d = r.data
    assert (d["entity_id"], d["state"], d["friendly_name"]) == ("light.entrance", "on", "Entrance light")
    assert d["attributes"]["brightness"] == 204 and "context" not in d["attributes"]


def _notify(r: SkillResult) -> None:
    assert (r.data["id"], r.data["topic"], r.data["channel"]) == ("sPs71M8A2T", "omniact-test", "ntfy")


def _news(r: SkillResult) -> None:
    h = r.data["headlines"]
    assert r.data["title"] == "World news" and [x["title"] for x in h] == ["Storm brings heavy rain", "Transit ticket agreed"]
    assert h[0]["published"] == "2026-12-13T06:00:00+00:00" and h[0]["summary"] == "Up to 30 mm expected."


def _wiki(r: SkillResult) -> None:
    assert (r.data["title"], r.data["kind"], r.data["url"]) == ("Umbrella", "standard", "https://en.wikipedia.org/wiki/Umbrella")


def _geo(r: SkillResult) -> None:
    p = r.data["places"][0]
    assert (p["name"], p["latitude"], p["longitude"], p["kind"]) == ("Eiffel Tower", 48.8582599, 2.2945006, "man_made")


def _key(env: str) -> dict[str, Any]:
    return {"api_key_env": env}


CASES = [
    Case("web_search", {"url": "https://en.wikipedia.org/", "query": "umbrella"},
         lambda b: {"base_url": b, **_key("T_SEARX")}, [("GET", "/search", SEARXNG)], _search,
         headers={"Authorization": f"Bearer {SECRET}"}),
    Case("query_weather_api", {"location": "Berlin", "query": "is it going to rain today"},
         lambda b: {"base_url": b, "geocoding_url": b},
         [("GET", "/v1/search", OPEN_METEO_GEO), ("GET", "/v1/forecast", OPEN_METEO_FORECAST)], _weather),
    Case("get_checklist", {"name": "organizing the dishes"}, lambda b: {"base_url": b, **_key("T_VIKUNJA")},
         [("GET", "/api/v1/projects", VIKUNJA_PROJECTS), ("GET", "/api/v1/projects/3/views/9/tasks", VIKUNJA_TASKS)],
         _checklist, headers={"Authorization": f"Bearer {SECRET}"}),
    Case("delivery_status", {"tracking_number": "1Z999AA10123456784"}, lambda b: {"base_url": b, **_key("T_AS")},
         [("GET", "/tracking/2024-10/trackings", AFTERSHIP)], _delivery, headers={"as-api-key": SECRET}),
    Case("calendar_events", {"start": "today", "end": None}, lambda b: {"base_url": f"{b}/cal/home.ics"},
         [("GET", "/cal/home.ics", (ICS, "text/calendar"))], _calendar, bad_body="<html>login</html>"),
    Case("shopping_list", {"action": "list", "item": None}, lambda b: {"base_url": b, **_key("T_GROCY")},
         [("GET", "/api/objects/products", GROCY_PRODUCTS), ("GET", "/api/objects/shopping_list", GROCY_LIST)],
         _shopping, headers={"GROCY-API-KEY": SECRET}),
    Case("home_state", {"entity_id": "light.entrance"}, lambda b: {"base_url": b, **_key("T_HA")},
         [("GET", "/api/states/light.entrance", HA_STATE)], _home, headers={"Authorization": f"Bearer {SECRET}"}),
    Case("send_notification", {"message": "Umbrella found at the entrance", "topic": "omniact-test"},
         lambda b: {"base_url": b, **_key("T_NTFY")}, [("POST", "/omniact-test", NTFY)], _notify,
         first_method="POST", headers={"Authorization": f"Bearer {SECRET}", "Priority": "3", "Title": "OmniAct"}),
    Case("news_headlines", {"feed": "world"}, lambda b: {"feeds": {"world": f"{b}/world.rss", "tech": f"{b}/tech.atom"}},
         [("GET", "/world.rss", (RSS, "application/rss+xml"))], _news, bad_body="<rss><channel><item>"),
    Case("encyclopedia_summary", {"title": "Umbrella"}, lambda b: {"base_url": b},
         [("GET", "/api/rest_v1/page/summary/Umbrella", WIKIPEDIA)], _wiki),
    Case("geocode", {"query": "Eiffel Tower"}, lambda b: {"base_url": b}, [("GET", "/search", NOMINATIM)], _geo),
]
IDS = [c.tool for c in CASES]


def _settings(case: Case, server: HTTPServer) -> dict[str, Any]:
    base = server.url_for("").rstrip("/")
    return {"provider": "http", **HTTP_LIMITS, case.tool: case.settings(base)}


def _serve(server: HTTPServer, case: Case) -> None:
    for method, path, body in case.routes:
        handler = server.expect_request(path, method=method, headers=case.headers or None)
        if isinstance(body, tuple):
            handler.respond_with_data(body[0], content_type=body[1])
        else:
            handler.respond_with_json(body)


@pytest.fixture
def secrets(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("T_SEARX", "T_VIKUNJA", "T_AS", "T_GROCY", "T_HA", "T_NTFY"):
        monkeypatch.setenv(name, SECRET)


def test_twelve_minus_local_time_are_covered(registry) -> None:
    assert {c.tool for c in CASES} == {s.name for s in registry} - {"current_time"}


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_success(case: Case, httpserver: HTTPServer, call, secrets) -> None:
    _serve(httpserver, case)
    result = call(case.tool, case.params, _settings(case, httpserver))
    assert result.code is ResultCode.OK, result.message
    assert result.data["provider"] != "offline"
    case.check(result)
    httpserver.check_assertions()  # every request matched a route (and carried the expected headers)
    assert SECRET not in result.model_dump_json()


def _slow(_req: Request) -> Response:
    time.sleep(0.8)  # past the 0.3 s read budget
    return Response("{}", content_type="application/json")


def _counting(handler: Callable[[Request], Response], seen: list[str],
              answered: Optional[list[str]] = None) -> Callable[[Request], Response]:
    # Counted on arrival: the server logs a request only once its (slow) handler returns.
    def wrapped(req: Request) -> Response:
        seen.append(req.method)
        try:
            return handler(req)
        finally:
            if answered is not None:
                answered.append(req.method)

    return wrapped


def _redirect(_req: Request) -> Response:
    return Response("", status=302, headers={"Location": "http://evil.example.com/steal"})


FAILURES = {
    # name: (handler factory, expected code, expected reason)
    "timeout": (lambda case: _slow, ResultCode.TIMEOUT, "timeout"),
    "http_500": (lambda case: lambda req: Response("oops", status=500), ResultCode.UNAVAILABLE, "http_status"),
    "oversize": (lambda case: lambda req: Response("x" * 5000, content_type="application/json"),
                 ResultCode.REJECTED, "too_large"),
    "bad_body": (lambda case: lambda req: Response(case.bad_body, content_type="application/json"),
                 ResultCode.FAILED, "bad_body"),
    "redirect": (lambda case: _redirect, ResultCode.REJECTED, "redirect_refused"),
}


@pytest.mark.parametrize("failure", list(FAILURES))
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_failure(case: Case, failure: str, httpserver: HTTPServer, call, secrets) -> None:
    make, code, reason = FAILURES[failure]
    seen: list[str] = []
    answered: list[str] = []
    httpserver.expect_request(re.compile(".*")).respond_with_handler(_counting(make(case), seen, answered))
    result = call(case.tool, case.params, _settings(case, httpserver))
    # The test server answers one request at a time: a slow answer the client gave up on
    # must finish here, or the next test's first request waits behind it and is retried.
    end = time.monotonic() + 5.0
    while len(answered) < len(seen) and time.monotonic() < end:
        time.sleep(0.01)
    assert (result.code, result.data.get("reason")) == (code, reason), result.message
    assert result.message.startswith(f"{case.tool}: ")
    assert SECRET not in result.model_dump_json()
    # Only GETs are retried (retries = 1); a POST is sent once.
    if failure in ("timeout", "http_500"):
        assert seen == ([case.first_method] * (2 if case.first_method == "GET" else 1))
    else:
        assert seen == [case.first_method]  # nothing followed to the other host, nothing retried


# -- tool-specific behaviour of the real providers ------------------------------

def _run(call, httpserver: HTTPServer, tool: str, params: dict[str, Any], **extra: Any) -> SkillResult:
    base = httpserver.url_for("").rstrip("/")
    return call(tool, params, {"provider": "http", **HTTP_LIMITS, tool: {"base_url": base, **extra}})


def test_web_search_query_carries_site_and_json_format(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_json(SEARXNG)
    _run(call, httpserver, "web_search", {"url": "en.wikipedia.org", "query": "umbrella"})
    args = httpserver.log[0][0].args
    assert (args["q"], args["format"]) == ("umbrella site:en.wikipedia.org", "json")


def test_web_search_schema_mismatch(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_json({"results": "not a list"})
    r = _run(call, httpserver, "web_search", {"url": None, "query": "x"})
    assert (r.code, r.data["reason"]) == (ResultCode.FAILED, "schema_mismatch")
    assert "results" in r.message


def test_weather_unknown_place_is_not_found(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/v1/search").respond_with_json({"generationtime_ms": 0.3})  # what Open-Meteo sends
    base = httpserver.url_for("").rstrip("/")
    r = call("query_weather_api", {"location": "Atlantis", "query": None},
             {"provider": "http", **HTTP_LIMITS, "query_weather_api": {"base_url": base, "geocoding_url": base}})
    assert r.code is ResultCode.NOT_FOUND


def test_weather_lat_lon_skips_geocoding_and_asks_for_the_day(httpserver: HTTPServer, call) -> None:
    forecast = json.loads(json.dumps(OPEN_METEO_FORECAST))
    forecast["daily"] = {k: (["2026-12-14"] if k == "time" else v) for k, v in forecast["daily"].items()}
    httpserver.expect_request("/v1/forecast").respond_with_json(forecast)
    base = httpserver.url_for("").rstrip("/")
    r = call("query_weather_api", {"location": "52.52,13.41", "query": "rain tomorrow?"},
             {"provider": "http", **HTTP_LIMITS, "query_weather_api": {"base_url": base, "geocoding_url": base}})
    assert r.code is ResultCode.OK and r.data["date"] == "2026-12-14" and r.data["current_temperature_c"] is None
    args = httpserver.log[0][0].args
    assert (args["start_date"], args["end_date"], args["latitude"]) == ("2026-12-14", "2026-12-14", "52.52")


def test_shopping_add_posts_product_or_note_and_is_not_retried(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/objects/products").respond_with_json(GROCY_PRODUCTS)
    httpserver.expect_request("/api/objects/shopping_list", method="POST").respond_with_json({"created_object_id": 8})
    httpserver.expect_request("/api/objects/shopping_list", method="GET").respond_with_json(GROCY_LIST)
    r = _run(call, httpserver, "shopping_list", {"action": "add", "item": "bananas"})
    assert r.code is ResultCode.OK, r.message
    r = _run(call, httpserver, "shopping_list", {"action": "add", "item": "birthday cake"})
    posts = [json.loads(req.get_data()) for req, _ in httpserver.log if req.method == "POST"]
    assert posts == [{"amount": 1, "shopping_list_id": 1, "product_id": 2},
                     {"amount": 1, "shopping_list_id": 1, "note": "birthday cake"}]


def test_shopping_add_failing_post_is_sent_once(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/objects/products").respond_with_json(GROCY_PRODUCTS)
    httpserver.expect_request("/api/objects/shopping_list", method="POST").respond_with_data("down", status=503)
    r = _run(call, httpserver, "shopping_list", {"action": "add", "item": "milk"})
    assert r.code is ResultCode.UNAVAILABLE
    assert sum(req.method == "POST" for req, _ in httpserver.log) == 1


def test_shopping_remove_deletes_the_matching_row(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/objects/products").respond_with_json(GROCY_PRODUCTS)
    httpserver.expect_request("/api/objects/shopping_list").respond_with_json(GROCY_LIST)
    httpserver.expect_request("/api/objects/shopping_list/6", method="DELETE").respond_with_data("", status=204)
    r = _run(call, httpserver, "shopping_list", {"action": "remove", "item": "birthday candles"})
    assert r.code is ResultCode.OK, r.message
    assert [req.path for req, _ in httpserver.log if req.method == "DELETE"] == ["/api/objects/shopping_list/6"]
    r = _run(call, httpserver, "shopping_list", {"action": "remove", "item": "caviar"})
    assert r.code is ResultCode.NOT_FOUND and "Milk" in r.message


def test_home_state_by_friendly_name_and_missing_entity(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/states").respond_with_json([HA_STATE])
    httpserver.expect_request("/api/states/light.garage").respond_with_json({"message": "Entity not found."}, status=404)
    r = _run(call, httpserver, "home_state", {"entity_id": "Entrance light"})
    assert r.code is ResultCode.OK and r.data["entity_id"] == "light.entrance"
    r = _run(call, httpserver, "home_state", {"entity_id": "light.garage"})
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "not_found")


def test_home_state_unavailable_entity(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/states/sensor.heater").respond_with_json(
        {"entity_id": "sensor.heater", "state": "unavailable", "attributes": {}})
    r = _run(call, httpserver, "home_state", {"entity_id": "sensor.heater"})
    assert r.code is ResultCode.UNAVAILABLE and r.data["state"] == "unavailable"


def test_ntfy_body_is_the_message(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/alerts", method="POST").respond_with_json({**NTFY, "topic": "alerts"})
    r = _run(call, httpserver, "send_notification", {"message": "Regen erwartet – Schirm mitnehmen", "topic": None},
             default_topic="alerts")
    assert r.code is ResultCode.OK, r.message
    assert httpserver.log[0][0].get_data().decode() == "Regen erwartet – Schirm mitnehmen"


def test_news_atom_feed_and_unknown_feed(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/tech.atom").respond_with_data(ATOM, content_type="application/atom+xml")
    base = httpserver.url_for("").rstrip("/")
    settings = {"provider": "http", **HTTP_LIMITS,
                "news_headlines": {"feeds": {"world": f"{base}/world.rss", "tech": f"{base}/tech.atom"}}}
    r = call("news_headlines", {"feed": "tech"}, settings)
    assert r.code is ResultCode.OK and r.data["headlines"][0] == {
        "title": "Local voice pipelines", "link": "https://tech.example.org/voice",
        "published": "2026-12-13T05:00:00+00:00", "summary": "Runs offline."}
    r = call("news_headlines", {"feed": "sports"}, settings)
    assert r.code is ResultCode.NOT_FOUND and "world" in r.message


def test_news_refuses_entity_declarations(httpserver: HTTPServer, call) -> None:
    bomb = '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]><rss><channel><title>&b;</title></channel></rss>'
    httpserver.expect_request("/world.rss").respond_with_data(bomb, content_type="application/rss+xml")
    base = httpserver.url_for("").rstrip("/")
    r = call("news_headlines", {"feed": None}, {"provider": "http", **HTTP_LIMITS,
                                                 "news_headlines": {"feeds": {"world": f"{base}/world.rss"}}})
    assert (r.code, r.data["reason"]) == (ResultCode.FAILED, "bad_body")


def test_wikipedia_same_host_redirect_is_followed_and_404_is_not_found(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/rest_v1/page/summary/Umbrellas").respond_with_data(
        "", status=302, headers={"Location": "/api/rest_v1/page/summary/Umbrella"})
    httpserver.expect_request("/api/rest_v1/page/summary/Umbrella").respond_with_json(WIKIPEDIA)
    httpserver.expect_request("/api/rest_v1/page/summary/Nope").respond_with_json(
        {"type": "https://mediawiki.org/wiki/HyperSwitch/errors/not_found", "title": "Not found.",
         "method": "get", "detail": "Page or revision not found.", "uri": "/en.wikipedia.org/v1/page/summary/Nope"},
        status=404)
    r = _run(call, httpserver, "encyclopedia_summary", {"title": "Umbrellas"})
    assert r.code is ResultCode.OK and r.data["title"] == "Umbrella"
    r = _run(call, httpserver, "encyclopedia_summary", {"title": "Nope"})
    assert r.code is ResultCode.NOT_FOUND


def test_geocode_no_result_is_not_found(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_json([])
    r = _run(call, httpserver, "geocode", {"query": "Nowhere Street 99"})
    assert r.code is ResultCode.NOT_FOUND
    assert httpserver.log[0][0].args["format"] == "jsonv2"


def test_delivery_unknown_number_and_bad_auth(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/tracking/2024-10/trackings").respond_with_json(
        {"meta": {"code": 200}, "data": {"trackings": []}})
    r = _run(call, httpserver, "delivery_status", {"tracking_number": "NOPE1234"})
    assert r.code is ResultCode.NOT_FOUND
    httpserver.clear()
    httpserver.expect_request("/tracking/2024-10/trackings").respond_with_json(
        {"meta": {"code": 401, "message": "Invalid API key.", "type": "Unauthorized"}, "data": {}}, status=401)
    r = _run(call, httpserver, "delivery_status", {"tracking_number": "NOPE1234"})
    assert (r.code, r.data["reason"]) == (ResultCode.REJECTED, "auth") and "api_key_env" in r.message
