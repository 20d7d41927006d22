"""Web-tool call latency: every tool's offline provider; the hardened HTTP
client against a loopback server (stdlib ``http.server``) next to plain
``urllib.request`` for the same request, so the cost of the safety checks shows;
and whole tool calls against real servers on loopback: a Radicale (CalDAV
calendar-query and ICS export of the tests' household calendar, 25 occurrences
in two weeks), Debian's MediaWiki (rest.php, and api.php with TextExtracts)
where it is installed, and, with ``--ha-python``, a Home Assistant with its
demo integration (see docs/web_tools.md for how to install them).

    python benchmarks/web_tools.py [--quick] [--out benchmarks/results] [--ha-python PATH]

Prints a table and writes ``web_tools.json`` and ``web_tools.csv``; each row
names the server (and version) it was measured against.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import tempfile
import threading
import time
import urllib.request
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any, Callable

from omniact_sdk.plugins import PluginHost
from omniact_sdk.skills import SkillContext
from omniact_web_tools.safe_http import HttpPolicy, SafeHttpClient

OFFLINE_CALLS: dict[str, dict[str, Any]] = {
    "web_search": {"url": None, "query": "simple steps for organizing the dishes"},
    "query_weather_api": {"location": None, "query": "rain today"},
    "get_checklist": {"name": "organizing the dishes"},
    "delivery_status": {"tracking_number": "JD014600003828172"},
    "calendar_events": {"start": "today", "end": None},
    "shopping_list": {"action": "list", "item": None},
    "home_state": {"entity_id": "entrance light"},
    "send_notification": {"message": "done", "topic": None},
    "news_headlines": {"feed": None},
    "encyclopedia_summary": {"title": "Umbrella"},
    "geocode": {"query": "Eiffel Tower"},
    "current_time": {"timezone": "Tokyo"},
}
BODY = json.dumps({"results": [{"url": f"https://example.org/{i}", "title": f"hit {i}", "content": "x" * 200}
                               for i in range(10)]}).encode()


_LEAD = "An umbrella is a folding canopy supported by ribs. It protects against rain."
# Answers in the shape of each service (see plugins/web_tools/tests for fuller samples).
ROUTES: dict[str, tuple[bytes, str]] = {
    "/search": (BODY, "application/json"),
    "/nominatim/search": (json.dumps([{"lat": "48.8582599", "lon": "2.2945006", "name": "Eiffel Tower",
                                       "display_name": "Eiffel Tower, Paris, France", "addresstype": "man_made"}]
                                     ).encode(), "application/json"),
    "/api/rest_v1/page/summary/Umbrella": (json.dumps({"type": "standard", "title": "Umbrella", "extract": _LEAD,
                                                       "description": "canopy"}).encode(), "application/json"),
    "/w/api.php": (json.dumps({"batchcomplete": True, "query": {"general": {
        "generator": "MediaWiki 1.39.10", "server": "http://127.0.0.1", "articlepath": "/wiki/$1",
        "scriptpath": "/w"}, "extensions": [{"name": "Parsoid"}]}}).encode(), "application/json"),
    "/w/rest.php/v1/page/Umbrella/with_html": (json.dumps({"id": 1, "key": "Umbrella", "title": "Umbrella",
        "html": f"<html><body><section><p>{_LEAD}</p><h2>History</h2><p>Old.</p></section></body></html>"}
                                                           ).encode(), "application/json"),
    "/news.rss": (("<?xml version='1.0'?><rss version='2.0'><channel><title>News</title>" + "".join(
        f"<item><title>Headline {i}</title><link>https://n.example/{i}</link>"
        f"<pubDate>Sun, 13 Dec 2026 0{i}:00:00 +0100</pubDate><description>&lt;p&gt;Text {i}&lt;/p&gt;</description>"
        "</item>" for i in range(10)) + "</channel></rss>").encode(), "application/rss+xml"),
}


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        body, kind = ROUTES.get(self.path.split("?", 1)[0], (b"not found", "text/plain"))
        self.send_response(200 if kind != "text/plain" else 404)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args: Any) -> None:
        pass


def _time(fn: Callable[[], Any], n: int) -> list[float]:
    fn()  # warm-up
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t0) * 1000)
    return out


def _row(name: str, kind: str, samples: list[float], server: str = "") -> dict[str, Any]:
    q = statistics.quantiles(samples, n=20)
    return {"case": name, "kind": kind, "server": server, "n": len(samples),
            "median_ms": round(statistics.median(samples), 3), "p95_ms": round(q[18], 3)}


def _tool(registry: Any, name: str, params: dict[str, Any], settings: dict[str, Any]) -> Callable[[], Any]:
    """One call of a tool; raises if it did not answer OK (a benchmark of failures measures nothing)."""
    skill = registry.get(name)
    p = skill.Params.model_validate(params)

    def run() -> Any:
        ctx = SkillContext(settings={"web_tools": settings})
        r = skill.execute(p, ctx)
        if not r.code.ok:
            raise RuntimeError(f"{name}: {r.code.value} {r.message}")
        return r

    return run


def _radicale_rows(registry: Any, n: int) -> list[dict[str, Any]]:
    """calendar_events against a real Radicale: CalDAV REPORT and ICS export, Basic auth."""
    from importlib.metadata import version

    from omniact_web_tools.testing.radicale import PASSWORD, USER, running, upload

    household = (Path(__file__).resolve().parents[1] / "plugins/web_tools/tests/data/household.ics").read_bytes()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for server in running(Path(folder)):
            url = upload(server, "household", household)
            base = {"timezone": "Europe/Berlin", "provider": "http", "retries": 0}
            window = {"start": "2026-12-14", "end": "2026-12-27"}
            label = f"Radicale {version('radicale')}"
            for provider in ("caldav", "ics"):
                call = _tool(registry, "calendar_events", window, {**base, "calendar_events": {
                    "provider": provider, "base_url": url, "username": USER, "api_key": PASSWORD}})
                assert len(call().data["events"]) == 25
                rows.append(_row(f"calendar_events, 2 weeks ({provider})", "real server", _time(call, n), label))
    return rows


def _mediawiki_rows(registry: Any, n: int) -> list[dict[str, Any]]:
    """encyclopedia_summary against Debian's MediaWiki: rest.php, and the Action API with TextExtracts."""
    from omniact_web_tools.testing.mediawiki import missing, running

    if missing():
        print(f"skipping MediaWiki: {missing()}")
        return []
    pages = {"Umbrella": "An '''umbrella''' is a folding canopy.<ref>Handbook.</ref> It protects against rain.\n\n"
                         "== History ==\nOld.\n", "Umbrellas": "#REDIRECT [[Umbrella]]\n"}
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for plain, extracts in running(Path(folder), pages):
            with urllib.request.urlopen(f"{plain.url}/api.php?action=query&meta=siteinfo&format=json") as resp:
                label = json.load(resp)["query"]["general"]["generator"]
            for wiki, how in ((plain, "rest.php"), (extracts, "api.php + TextExtracts")):
                skill = registry.get("encyclopedia_summary")
                ctx = SkillContext(settings={"web_tools": {"provider": "http", "retries": 0,
                                                           "encyclopedia_summary": {"base_url": wiki.url}}})
                params = skill.Params.model_validate({"title": "Umbrella"})

                def ask(skill: Any = skill, params: Any = params, ctx: Any = ctx) -> None:  # detection cached in ctx
                    if not skill.execute(params, ctx).code.ok:
                        raise RuntimeError("encyclopedia_summary did not answer")

                rows.append(_row(f"encyclopedia_summary, {how}", "real server", _time(ask, n), label))
    return rows


def _home_assistant_rows(registry: Any, ha_python: str, n: int) -> list[dict[str, Any]]:
    from omniact_web_tools.testing.home_assistant import running as ha_running

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for ha in ha_running(ha_python, Path(folder)):
            settings = {"provider": "http", "retries": 0, "home_state": {"base_url": ha.url, "api_key": ha.token}}
            label = f"Home Assistant {ha.version} (demo)"
            rows.append(_row("home_state, entity id", "real server", _time(
                _tool(registry, "home_state", {"entity_id": "light.bed_light"}, settings), n), label))
            rows.append(_row("home_state, friendly name", "real server", _time(
                _tool(registry, "home_state", {"entity_id": "Ceiling Lights"}, settings), n), label))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few repetitions (CI smoke)")
    ap.add_argument("--out", default="benchmarks/results", help="folder for web_tools.json / .csv")
    ap.add_argument("--ha-python", default=None, help="python of a venv with homeassistant installed")
    args = ap.parse_args(argv)
    n = 20 if args.quick else 300
    n_real = 10 if args.quick else 50

    rows = []
    registry = PluginHost(only=["web_tools.*"], builtins=False).skills()
    ctx = SkillContext(settings={"web_tools": {"fixed_now": "2026-12-13T09:15:00+01:00", "timezone": "Europe/Berlin"}})
    for name, params in OFFLINE_CALLS.items():
        skill = registry.get(name)
        p = skill.Params.model_validate(params)
        rows.append(_row(name, "offline", _time(lambda: skill.execute(p, ctx), n)))

    server = ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_port}/search?q=x&format=json"
    try:
        client = SafeHttpClient(HttpPolicy(), [url])
        rows.append(_row("GET 2.3 kB JSON", "safe_http", _time(lambda: client.get(url).json(), n)))
        rows.append(_row("GET 2.3 kB JSON", "urllib", _time(
            lambda: json.loads(urllib.request.urlopen(url, timeout=5).read()), n)))
        search = registry.get("web_search")
        sp = search.Params.model_validate({"url": None, "query": "x"})
        hctx = SkillContext(settings={"web_tools": {"web_search": {
            "provider": "searxng", "base_url": f"http://127.0.0.1:{server.server_port}"}}})
        rows.append(_row("web_search via SearXNG-shaped server", "http tool", _time(lambda: search.execute(sp, hctx), n)))
        base = f"http://127.0.0.1:{server.server_port}"
        http_calls = [
            ("encyclopedia_summary, Wikimedia REST", "encyclopedia_summary", {"title": "Umbrella"},
             {"base_url": base, "api": "wikimedia"}),
            ("encyclopedia_summary, MediaWiki rest.php + siteinfo", "encyclopedia_summary", {"title": "Umbrella"},
             {"base_url": base, "api": "rest"}),
            ("news_headlines, RSS 2.0 (10 items)", "news_headlines", {"feed": "news"},
             {"feeds": {"news": f"{base}/news.rss"}}),
            ("geocode, Nominatim jsonv2", "geocode", {"query": "the Eiffel Tower"}, {"base_url": f"{base}/nominatim"}),
        ]
        for label, tool, params, own in http_calls:
            rows.append(_row(label, "http tool", _time(_tool(registry, tool, params, {
                "provider": "http", "retries": 0, tool: own}), n), "loopback, service-shaped"))
    finally:
        server.shutdown()
    rows += _radicale_rows(registry, n_real)
    rows += _mediawiki_rows(registry, n_real)
    if args.ha_python:
        rows += _home_assistant_rows(registry, args.ha_python, n_real)

    print(f"{'case':40} {'kind':11} {'server':30} {'n':>4} {'median ms':>10} {'p95 ms':>8}")
    for r in rows:
        print(f"{r['case']:40} {r['kind']:11} {r['server']:30} {r['n']:>4} {r['median_ms']:>10.3f} {r['p95_ms']:>8.3f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "web_tools.json").write_text(json.dumps({"quick": args.quick, "rows": rows}, indent=1))
    with (out / "web_tools.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
