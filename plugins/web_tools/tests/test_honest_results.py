"""A service that answered but could not do it is a code, never an empty OK;
what the report speaks is what a person would say.

Shapes: SearXNG's JSON (``unresponsive_engines`` as [engine, error] pairs),
Home Assistant's ``/api/states`` (``unknown`` is a normal state), Nominatim's
jsonv2 (an empty list for a query with a word no name has)."""

from __future__ import annotations

from typing import Any

from pytest_httpserver import HTTPServer
from werkzeug import Request, Response

from omniact_sdk.actions import CallOutcome, ResultCode, SkillCall
from omniact_sdk.planners.intent.report import ItemRecord, compose_report

LIMITS: dict[str, Any] = {"timeout_s": 2, "retries": 0}
EIFFEL = {"place_id": 88208197, "osm_type": "way", "osm_id": 5013364, "lat": "48.8582599", "lon": "2.2945006",
          "category": "man_made", "type": "tower", "place_rank": 30, "importance": 0.61, "addresstype": "man_made",
          "name": "Eiffel Tower", "display_name": "Eiffel Tower, 5, Avenue Anatole France, Paris, 75007, France"}
HIT = {"url": "https://kitchen.example.org/dishes", "title": "How to organise the dishes after dinner: a complete guide",
       "content": "Scrape the plates first. Then sort by kind. Stack plates, bowls and cups separately.",
       "engine": "duckduckgo", "score": 1.0, "category": "general"}


def _searx(results: list[dict[str, Any]], failed: list[list[str]]) -> dict[str, Any]:
    return {"query": "organizing dishes", "number_of_results": 0, "results": results, "answers": [],
            "corrections": [], "infoboxes": [], "suggestions": [], "unresponsive_engines": failed}


def _run(call, server: HTTPServer, tool: str, params: dict[str, Any]):
    return call(tool, params, {"provider": "http", **LIMITS, tool: {"base_url": server.url_for("").rstrip("/")}})


def test_every_engine_failing_is_unavailable(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_json(
        _searx([], [["google", "timeout"], ["duckduckgo", "CAPTCHA"], ["bing", "HTTP error"]]))
    r = _run(call, httpserver, "web_search", {"url": None, "query": "organizing dishes"})
    assert (r.code, r.data["reason"]) == (ResultCode.UNAVAILABLE, "engines_failed")
    assert r.data["unresponsive_engines"] == ["google timeout", "duckduckgo CAPTCHA", "bing HTTP error"]


def test_no_results_is_not_found_and_partial_results_say_so(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_json(_searx([], []))
    r = _run(call, httpserver, "web_search", {"url": None, "query": "organizing dishes"})
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "no_results")
    httpserver.clear()
    httpserver.expect_request("/search").respond_with_json(_searx([HIT], [["google", "timeout"]]))
    r = _run(call, httpserver, "web_search", {"url": None, "query": "organizing dishes"})
    assert r.code is ResultCode.OK and r.data["unresponsive_engines"] == ["google timeout"]
    assert r.message == ("The top result is How to organise the dishes after dinner: a complete guide: Scrape the "
                         "plates first. Then sort by kind. Stack plates, bowls and cups separately.")


def test_older_searx_lists_engine_names(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_json(_searx([], ["wikipedia", "qwant"]))
    r = _run(call, httpserver, "web_search", {"url": None, "query": "x"})
    assert (r.code, r.data["unresponsive_engines"]) == (ResultCode.UNAVAILABLE, ["wikipedia", "qwant"])


def test_home_assistant_unknown_is_a_state_unavailable_is_not(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/states/button.doorbell").respond_with_json(
        {"entity_id": "button.doorbell", "state": "unknown", "attributes": {"friendly_name": "Doorbell"},
         "last_changed": "2026-12-13T07:00:00+00:00"})
    httpserver.expect_request("/api/states/light.porch").respond_with_json(
        {"entity_id": "light.porch", "state": "unavailable",
         "attributes": {"friendly_name": "Porch light", "restored": True}})
    r = _run(call, httpserver, "home_state", {"entity_id": "button.doorbell"})
    assert (r.code, r.data["state"], r.message) == (ResultCode.OK, "unknown", "Doorbell has no state yet.")
    r = _run(call, httpserver, "home_state", {"entity_id": "light.porch"})
    assert (r.code, r.data["reason"]) == (ResultCode.UNAVAILABLE, "entity_unavailable")
    assert r.message == "home_state: Porch light is unavailable (Home Assistant cannot reach the device)"


def _nominatim(req: Request) -> Response:
    import json

    q = req.args["q"].lower()
    found = [EIFFEL] if q == "eiffel tower" else [{**EIFFEL, "name": "The Hague", "display_name": "The Hague, "
                                                   "South Holland, Netherlands", "lat": "52.07", "lon": "4.30"}] \
        if q == "the hague" else []  # Nominatim matches every word: "the eiffel tower" has none
    return Response(json.dumps(found), content_type="application/json")


def test_geocode_strips_determiners_then_retries_as_given(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/search").respond_with_handler(_nominatim)
    r = _run(call, httpserver, "geocode", {"query": "the Eiffel Tower?"})
    assert (r.code, r.data["searched"]) == (ResultCode.OK, "Eiffel Tower")
    assert r.message == ("Eiffel Tower, 5, Avenue Anatole France, Paris, 75007, France is at latitude 48.8583, "
                         "longitude 2.2945.")
    r = _run(call, httpserver, "geocode", {"query": "The Hague"})
    assert (r.code, r.data["searched"]) == (ResultCode.OK, "The Hague")
    assert [req.args["q"] for req, _ in httpserver.log] == ["Eiffel Tower", "Hague", "The Hague"]
    r = _run(call, httpserver, "geocode", {"query": "the moon base"})
    assert r.code is ResultCode.NOT_FOUND and "moon base | the moon base" in r.message


def test_the_spoken_report_has_no_internal_fields(httpserver: HTTPServer, call, registry) -> None:
    httpserver.expect_request("/search").respond_with_json(_searx([HIT], []))
    httpserver.expect_request("/api/states/light.entrance").respond_with_json(
        {"entity_id": "light.entrance", "state": "on", "attributes": {"friendly_name": "Entrance light"}})
    items = []
    for tool, params in (("web_search", {"url": None, "query": "organizing dishes"}),
                         ("home_state", {"entity_id": "light.entrance"})):
        r = _run(call, httpserver, tool, params)
        c = SkillCall(action=tool, parameters=params)
        items.append(ItemRecord(clause=tool, skill=registry.get(tool), call=c, status="done",
                                outcome=CallOutcome(call=c, result=r)))
    text = compose_report(items, set())
    assert text == ("From the web search: The top result is How to organise the dishes after dinner: a complete "
                    "guide: Scrape the plates first. Then sort by kind. Stack plates, bowls and cups separately. "
                    "From the home state: Entrance light is on.")
    for leak in ("provider", "searxng", "hits", "query", "light.entrance", "..."):
        assert leak not in text


def test_a_checklist_with_no_steps_is_not_found(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/v1/projects").respond_with_json([
        {"id": 3, "title": "Organizing the dishes", "is_archived": False,
         "views": [{"id": 9, "title": "List", "project_id": 3, "view_kind": "list", "position": 100}]}])
    httpserver.expect_request("/api/v1/projects/3/views/9/tasks").respond_with_json([])
    r = _run(call, httpserver, "get_checklist", {"name": "organizing the dishes"})
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "empty_checklist")
