"""``encyclopedia_summary(title)``: the lead of an encyclopedia article from
Wikipedia's REST summary, or a self-hosted MediaWiki's Action API (TextExtracts)
or core REST API (``rest.php``), whichever the base URL offers
(:mod:`..wiki`); or offline data."""

from __future__ import annotations

from typing import Any, Callable, Literal, Optional
from urllib.parse import quote

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, not_found
from ..safe_http import HttpResponse
from ..settings import ToolSettings, UrlStr
from ..spoken import BUDGET, sentences_within
from ..wiki import SCRIPT_PATHS, WikiApi, lead_text, redirect_target, siteinfo_api


class Params(SkillParams):
    title: str = Field(min_length=1, max_length=300, description="Article title or topic, e.g. 'Umbrella'.")


class Result(ResultModel):
    title: str
    description: Optional[str]
    extract: str
    url: Optional[str]
    kind: str  # "standard" or "disambiguation"


class Settings(ToolSettings):
    base_url: Optional[UrlStr] = "https://en.wikipedia.org"
    api: Literal["auto", "wikimedia", "action", "rest"] = Field(
        default="auto", description="auto: detected once per base_url (Wikimedia REST, then api.php siteinfo)")
    script_path: Optional[str] = Field(default=None, pattern=r"^(/[A-Za-z0-9._~-]+)*$",
                                       description="where api.php and rest.php live below base_url (default: /w, then none)")


def _summary_path(env: ToolEnv, title: str) -> str:
    return f"{env.url()}/api/rest_v1/page/summary/{quote(title.replace(' ', '_'), safe='')}"


def _summary_probe(env: ToolEnv, title: str) -> Optional[HttpResponse]:
    """The summary answer if the base URL serves the Wikimedia REST API (a JSON
    answer, or a JSON 404 in its error format: "no page of that name"); None for
    anything else: a plain 404, or the HTML page a wiki that routes every path to
    index.php redirects to (MediaWiki behind ``php -S`` or a catch-all rewrite)."""
    resp = env.http().get(_summary_path(env, title), params={"redirect": "true"}, accept=(404,),
                          headers={"Accept": "application/json"})
    if resp.status != 404:
        return resp if "json" in (resp.headers.get("Content-Type") or "").lower() else None
    try:
        body = resp.json()
    except SkillFailure:
        return None  # an HTML 404 from a web server: no such API here
    return resp if isinstance(body, dict) and "HyperSwitch" in str(body.get("type", "")) else None


def _siteinfo(env: ToolEnv, base: str, paths: tuple[str, ...]) -> WikiApi:
    for path in paths:
        url = f"{base}{path}"
        resp = env.http().get(f"{url}/api.php", accept=(404,), params={
            "action": "query", "meta": "siteinfo", "siprop": "general|extensions", "format": "json",
            "formatversion": "2"})
        if resp.status == 404:
            continue
        try:
            found = siteinfo_api(url, resp.json())
        except SkillFailure:
            found = None
        if found is not None:
            return found
    tried = ", ".join(f"{base}{p}/api.php" for p in paths)
    raise SkillFailure(ResultCode.UNAVAILABLE, f"{base} offers neither the Wikimedia REST API nor MediaWiki's "
                       f"api.php (tried {tried}); set script_path or api", reason="config")


def _wikimedia(title: str, resp: HttpResponse) -> Result:
    if resp.status == 404:
        raise SkillFailure(ResultCode.NOT_FOUND, f"{resp.url} answered 404 Not Found", reason="not_found", status=404)
    page = parse_wire(_Summary, resp.json(), "Wikipedia")
    if page.type not in ("standard", "disambiguation"):
        raise SkillFailure(ResultCode.NOT_FOUND, f"no article called {title!r} ({page.type})", reason="not_found")
    url = (page.content_urls.desktop or {}).get("page") if page.content_urls else None
    return Result(title=page.title, description=page.description, extract=page.extract,
                  url=url if isinstance(url, str) else None, kind=page.type)


class _ActionPage(WireModel):
    title: str
    missing: bool = False
    invalid: bool = False
    extract: Optional[str] = None
    fullurl: Optional[str] = None
    pageprops: dict[str, Any] = {}


class _ActionQuery(WireModel):
    pages: list[_ActionPage] = []


class _ActionAnswer(WireModel):
    query: Optional[_ActionQuery] = None


def _action(env: ToolEnv, api: WikiApi, title: str) -> Result:
    resp = env.http().get(f"{api.script_url}/api.php", params={
        "action": "query", "prop": "extracts|info|pageprops", "exintro": "1", "explaintext": "1",
        "inprop": "url", "ppprop": "disambiguation", "redirects": "1", "titles": title,
        "format": "json", "formatversion": "2"})
    answer = parse_wire(_ActionAnswer, resp.json(), "MediaWiki api.php")
    pages = answer.query.pages if answer.query else []
    if not pages or pages[0].missing or pages[0].invalid:
        raise SkillFailure(ResultCode.NOT_FOUND, f"no article called {title!r}", reason="not_found")
    page = pages[0]
    extract = " ".join((page.extract or "").split())
    if not extract:
        raise SkillFailure(ResultCode.FAILED, f"the article {page.title!r} has no text to summarise",
                           reason="empty_article")
    kind = "disambiguation" if "disambiguation" in page.pageprops else "standard"
    return Result(title=page.title, description=None, extract=extract, url=page.fullurl, kind=kind)


class _RestPage(WireModel):
    title: str
    key: str
    html: str


def _rest(env: ToolEnv, api: WikiApi, title: str) -> Result:
    http = env.http()
    for _hop in range(2):  # a redirect page, then its target (MediaWiki follows no double redirects either)
        path = quote(title.replace(" ", "_"), safe="")
        resp = http.get(f"{api.script_url}/rest.php/v1/page/{path}/with_html")
        page = parse_wire(_RestPage, resp.json(), "MediaWiki rest.php")
        target = redirect_target(page.html)
        if target is None:
            break
        title = target
    extract = lead_text(page.html)
    if not extract:
        raise SkillFailure(ResultCode.FAILED, f"the article {page.title!r} has no lead paragraph to summarise",
                           reason="empty_article")
    url = api.article_url.replace("$1", quote(page.key, safe="/:")) if api.article_url else None
    return Result(title=page.title, description=None, extract=extract, url=url, kind="standard")


class _Page(WireModel):
    desktop: Optional[dict[str, Any]] = None


class _Summary(WireModel):
    type: str = "standard"
    title: str
    extract: str
    description: Optional[str] = None
    content_urls: Optional[_Page] = None


class EncyclopediaSummary(WebTool):
    """A short encyclopedia summary of a topic (a few sentences)."""

    name = "encyclopedia_summary"
    informational = True
    Params = Params
    Result = Result
    Settings = Settings
    service = "wikipedia"  # any MediaWiki: the API is detected (see wiki.py)
    examples = (
        'tell me about <the Eiffel Tower>',
        'what is <photosynthesis>',
        'who was <Ada Lovelace>',
        'give me a summary of <the Roman Empire>',
        'what does the encyclopedia say about <volcanoes>',
        'look up <jazz> on wikipedia',
        'explain what <a robot arm> is',
    )
    sentences = (
        "(what is|what are|who is|who was) [a|an|the] {title} (according to|on|in) (wikipedia|the encyclopedia)",
        "(look up|summarize) {title} (on wikipedia|in the encyclopedia)",
        "(give|read) me [a|the] [wikipedia|encyclopedia] summary (of|about) [the] {title}",
        "tell me about [the] {title} from (wikipedia|the encyclopedia)",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        title = params.title.strip()
        base = env.url()
        known: dict[str, WikiApi] = env.resource("api", dict)  # detected once per deployment and URL
        api = known.get(base) or (WikiApi("wikimedia", base) if s.api == "wikimedia" else None)
        if api is None and s.api == "auto":
            probe = _summary_probe(env, title)
            if probe is not None:
                known[base] = WikiApi("wikimedia", base)
                return _wikimedia(title, probe)
        if api is None:
            api = _siteinfo(env, base, (s.script_path,) if s.script_path is not None else SCRIPT_PATHS)
            if s.api != "auto":
                api = WikiApi(s.api, api.script_url, api.article_url, api.generator)
            known[base] = api
        if api.kind == "wikimedia":
            return _wikimedia(title, env.http().get(_summary_path(env, title), params={"redirect": "true"},
                                                    headers={"Accept": "application/json"}, accept=(404,)))
        if api.kind == "action":
            return _action(env, api, title)
        return _rest(env, api, title)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        arts = {a["title"]: a for a in env.data("encyclopedia")["articles"]}
        key = best_match(params.title, {t: a.get("aliases", []) for t, a in arts.items()})
        if key is None:
            raise not_found("encyclopedia article", params.title, arts)
        a = arts[key]
        return Result(title=a["title"], description=a.get("description"), extract=a["extract"],
                      url=f"offline://encyclopedia/{a['title'].replace(' ', '_')}", kind="standard")

    def result_message(self, result: Result) -> str:
        if result.kind == "disambiguation":
            return f"{result.title} can mean several things; ask about a more specific one."
        return sentences_within(result.extract, BUDGET) or f"The article {result.title} has no summary."


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(EncyclopediaSummary())
