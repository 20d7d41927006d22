"""encyclopedia_summary against the three APIs a wiki may offer, each served on
loopback in the shape MediaWiki 1.39 and Wikipedia answer: the Wikimedia REST
summary, MediaWiki core's rest.php (Parsoid HTML) and the Action API with
TextExtracts; and the detection of which one a base URL offers."""

from __future__ import annotations

import json
import re
from typing import Any, Callable

from pytest_httpserver import HTTPServer
from werkzeug import Request, Response

from omniact_sdk.actions import ResultCode
from omniact_sdk.skills import SkillContext

LIMITS: dict[str, Any] = {"timeout_s": 2, "retries": 0}
APACHE_404 = ("<!DOCTYPE HTML PUBLIC \"-//IETF//DTD HTML 2.0//EN\">\n<html><head><title>404 Not Found</title></head>"
              "<body><h1>Not Found</h1><p>The requested URL was not found on this server.</p></body></html>")
PARSOID_HTML = (
    '<!DOCTYPE html>\n<html prefix="dc: http://purl.org/dc/terms/ mw: http://mediawiki.org/rdf/">'
    '<head prefix="mwr: http://127.0.0.1/wiki/Special:Redirect/"><meta charset="utf-8"/>'
    '<meta property="mw:pageId" content="12"/><title>Umbrella</title>'
    '<style data-mw-deduplicate="TemplateStyles:r1">.hatnote{font-style:italic}</style></head>'
    '<body id="mwAA" lang="en" class="mw-content-ltr sitedir-ltr ltr mw-body-content parsoid-body mediawiki '
    'mw-parser-output" dir="ltr"><section data-mw-section-id="0" id="mwAQ">'
    '<div role="note" class="hatnote navigation-not-searchable">For the film, see <a href="./Umbrella_(film)">'
    'Umbrella (film)</a>.</div>'
    '<table class="infobox"><tbody><tr><th>Type</th><td>Canopy</td></tr></tbody></table>'
    '<p id="mwAg">An <b>umbrella</b> or <b>parasol</b> is a folding canopy supported by wooden or metal ribs'
    '<sup about="#mwt3" class="mw-ref reference" id="cite_ref-1" rel="dc:references" typeof="mw:Extension/ref">'
    '<a href="./Umbrella#cite_note-1"><span class="mw-reflink-text">[1]</span></a></sup>. '
    'It is usually mounted on a wooden, metal or plastic pole.</p>'
    '<p id="mwAw">Umbrellas protect against rain and sunlight.</p></section>'
    '<section data-mw-section-id="1" id="mwBA"><h2 id="History">History</h2>'
    '<p id="mwBQ">The basic umbrella was invented more than 4,000 years ago.</p></section></body></html>')


def _siteinfo(server: HTTPServer, *, text_extracts: bool, script: str = "/w") -> dict[str, Any]:
    host = server.url_for("").rstrip("/")
    extensions = [{"type": "parserhook", "name": "ParserFunctions", "version": "1.6.0", "license-name": "GPL-2.0-or-later"},
                  {"type": "other", "name": "Parsoid", "descriptionmsg": "parsoid-desc"}]
    if text_extracts:
        extensions.append({"type": "other", "name": "TextExtracts", "descriptionmsg": "textextracts-desc",
                           "license-name": "GPL-2.0-or-later"})
    return {"batchcomplete": True, "query": {
        "general": {"mainpage": "Main Page", "base": f"{host}/wiki/Main_Page", "sitename": "Household wiki",
                    "generator": "MediaWiki 1.39.10", "phpversion": "8.2.26", "dbtype": "sqlite",
                    "server": host, "servername": "127.0.0.1", "articlepath": "/wiki/$1", "scriptpath": script,
                    "script": f"{script}/index.php", "lang": "en", "case": "first-letter", "wikiid": "household"},
        "extensions": extensions}}


def _no_wikimedia(server: HTTPServer) -> None:
    server.expect_request(re.compile(r"^/api/rest_v1/.*")).respond_with_data(
        APACHE_404, status=404, content_type="text/html; charset=iso-8859-1")


def _api_php(siteinfo: dict[str, Any], query: dict[str, Any]) -> Callable[[Request], Response]:
    """One api.php, two questions: siteinfo, and the page query."""

    def answer(req: Request) -> Response:
        body = siteinfo if req.args.get("meta") == "siteinfo" else query
        return Response(json.dumps(body), content_type="application/json; charset=utf-8")

    return answer


def _settings(server: HTTPServer, **own: Any) -> dict[str, Any]:
    return {"provider": "http", **LIMITS,
            "encyclopedia_summary": {"base_url": server.url_for("").rstrip("/"), **own}}


def test_mediawiki_core_rest_php_is_detected_and_read(httpserver: HTTPServer, call) -> None:
    _no_wikimedia(httpserver)
    httpserver.expect_request("/w/api.php", query_string=None).respond_with_json(_siteinfo(httpserver, text_extracts=False))
    httpserver.expect_request("/w/rest.php/v1/page/Umbrella/with_html").respond_with_json({
        "id": 12, "key": "Umbrella", "title": "Umbrella", "latest": {"id": 31, "timestamp": "2026-11-30T12:00:00Z"},
        "content_model": "wikitext", "license": {"url": "", "title": ""}, "html": PARSOID_HTML})
    ctx = SkillContext()
    r = call("encyclopedia_summary", {"title": "Umbrella"}, _settings(httpserver), ctx=ctx)
    assert r.code is ResultCode.OK, r.message
    assert r.data["extract"] == ("An umbrella or parasol is a folding canopy supported by wooden or metal ribs. "
                                 "It is usually mounted on a wooden, metal or plastic pole.\n"
                                 "Umbrellas protect against rain and sunlight.")
    assert r.data["url"] == httpserver.url_for("/wiki/Umbrella")
    assert "[1]" not in r.message and "film" not in r.message and "History" not in r.message
    paths = [req.path for req, _ in httpserver.log]
    assert paths == ["/api/rest_v1/page/summary/Umbrella", "/w/api.php", "/w/rest.php/v1/page/Umbrella/with_html"]
    # Detected once per deployment: the next call goes straight to rest.php.
    call("encyclopedia_summary", {"title": "Umbrella"}, _settings(httpserver), ctx=ctx)
    assert [req.path for req, _ in httpserver.log][3:] == ["/w/rest.php/v1/page/Umbrella/with_html"]


def test_mediawiki_core_missing_page_is_not_found(httpserver: HTTPServer, call) -> None:
    _no_wikimedia(httpserver)
    httpserver.expect_request("/w/api.php").respond_with_json(_siteinfo(httpserver, text_extracts=False))
    httpserver.expect_request("/w/rest.php/v1/page/Nope/with_html").respond_with_json(
        {"messageTranslations": {"en": "The specified page (Nope) does not exist"}, "httpCode": 404,
         "httpReason": "Not Found"}, status=404)
    r = call("encyclopedia_summary", {"title": "Nope"}, _settings(httpserver))
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "not_found")


def test_action_api_with_text_extracts_at_the_root_script_path(httpserver: HTTPServer, call) -> None:
    _no_wikimedia(httpserver)
    httpserver.expect_request("/w/api.php").respond_with_data(APACHE_404, status=404, content_type="text/html")
    siteinfo = _siteinfo(httpserver, text_extracts=True, script="")
    extract = {"batchcomplete": True, "query": {
        "normalized": [{"fromencoded": False, "from": "umbrellas", "to": "Umbrellas"}],
        "redirects": [{"from": "Umbrellas", "to": "Umbrella"}],
        "pages": [{"pageid": 12, "ns": 0, "title": "Umbrella", "contentmodel": "wikitext", "pagelanguage": "en",
                   "touched": "2026-11-30T12:00:00Z", "lastrevid": 31, "length": 5120,
                   "fullurl": httpserver.url_for("/index.php/Umbrella"), "canonicalurl": "x",
                   "extract": "An umbrella or parasol is a folding canopy supported by wooden or metal ribs. "
                              "It is usually mounted on a wooden pole."}]}}
    httpserver.expect_request("/api.php").respond_with_handler(_api_php(siteinfo, extract))
    r = call("encyclopedia_summary", {"title": "umbrellas"}, _settings(httpserver))
    assert r.code is ResultCode.OK, r.message
    assert (r.data["title"], r.data["url"]) == ("Umbrella", httpserver.url_for("/index.php/Umbrella"))
    asked = httpserver.log[-1][0].args
    assert (asked["prop"], asked["explaintext"], asked["redirects"]) == ("extracts|info|pageprops", "1", "1")
    assert r.message == ("An umbrella or parasol is a folding canopy supported by wooden or metal ribs. "
                         "It is usually mounted on a wooden pole.")


def test_action_api_missing_page(httpserver: HTTPServer, call) -> None:
    missing = {"batchcomplete": True, "query": {"pages": [{"ns": 0, "title": "Nope", "missing": True}]}}
    httpserver.expect_request("/api.php").respond_with_handler(
        _api_php(_siteinfo(httpserver, text_extracts=True, script=""), missing))
    r = call("encyclopedia_summary", {"title": "Nope"}, _settings(httpserver, api="action", script_path=""))
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "not_found")
    assert [req.path for req, _ in httpserver.log] == ["/api.php", "/api.php"]  # no Wikimedia probe when api is set


def test_nothing_wiki_like_is_a_config_error(httpserver: HTTPServer, call) -> None:
    _no_wikimedia(httpserver)
    httpserver.expect_request(re.compile(r".*api\.php$")).respond_with_data(
        APACHE_404, status=404, content_type="text/html")
    r = call("encyclopedia_summary", {"title": "Umbrella"}, _settings(httpserver))
    assert (r.code, r.data["reason"]) == (ResultCode.UNAVAILABLE, "config")
    assert "script_path" in r.message


def test_wikipedia_summary_needs_one_request(httpserver: HTTPServer, call) -> None:
    httpserver.expect_request("/api/rest_v1/page/summary/Umbrella").respond_with_json({
        "type": "standard", "title": "Umbrella", "pageid": 31929, "lang": "en",
        "description": "Canopy designed to protect against rain or sunlight",
        "content_urls": {"desktop": {"page": "https://en.wikipedia.org/wiki/Umbrella"}},
        "extract": "An umbrella or parasol is a folding canopy supported by wooden or metal ribs."})
    r = call("encyclopedia_summary", {"title": "Umbrella"}, _settings(httpserver))
    assert r.code is ResultCode.OK and len(httpserver.log) == 1
    assert r.message == "An umbrella or parasol is a folding canopy supported by wooden or metal ribs."
