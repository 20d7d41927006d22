"""``web_search(url, query)``: SearXNG's JSON API, or a local corpus offline.

``url`` only narrows the search to one site; it is never fetched, so a planner
cannot use it to reach another host.
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Union
from urllib.parse import urlsplit

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import tokens
from ..settings import ToolSettings
from ..spoken import BUDGET, sentences_within


class Params(SkillParams):
    url: Optional[str] = Field(default=None, max_length=2048,
                               description="Optional site to search within (e.g. en.wikipedia.org); never fetched.")
    query: str = Field(min_length=1, max_length=500, description="What to search for.")


class Hit(ResultModel):
    title: str
    url: str
    snippet: str
    source: str


class Result(ResultModel):
    query: str
    site: Optional[str]
    hits: list[Hit]
    answers: list[str]
    unresponsive_engines: list[str] = []  # engines that failed while others answered


class Settings(ToolSettings):
    max_results: int = Field(default=5, ge=1, le=20)
    language: Optional[str] = Field(default=None, max_length=16, description="SearXNG language, e.g. en-US")
    categories: Optional[str] = Field(default=None, max_length=100, description="SearXNG categories, e.g. general")


class _SearxHit(WireModel):
    url: str
    title: str = ""
    content: Optional[str] = ""
    engine: str = ""


class _SearxAnswer(WireModel):
    answer: str = ""


class _SearxResponse(WireModel):
    results: list[_SearxHit]
    answers: list[Union[str, _SearxAnswer]] = []
    # SearXNG: [["google", "timeout"], ...]; older searx: engine names.
    unresponsive_engines: list[Union[str, list[Any]]] = []

    def failed_engines(self) -> list[str]:
        out = []
        for entry in self.unresponsive_engines:
            if isinstance(entry, str):
                out.append(entry)
            elif entry:
                out.append(" ".join(str(x) for x in entry[:2]))
        return out


def site_of(url: Optional[str]) -> Optional[str]:
    """The host part of ``url`` ('https://x.org/a' or 'x.org' -> 'x.org')."""
    if not url or not url.strip():
        return None
    text = url.strip()
    host = urlsplit(text if "//" in text else f"//{text}").hostname
    return host.lower().removeprefix("www.") if host else None


def _on_site(url: str, site: Optional[str]) -> bool:
    if site is None:
        return True
    host = (urlsplit(url).hostname or "").lower().removeprefix("www.")
    return host == site or host.endswith("." + site)


class WebSearch(WebTool):
    """Search the web and return the top results (title, URL, snippet). Use it for
    facts, how-to steps and anything not covered by a more specific tool."""

    name = "web_search"
    informational = True
    source_label = "the web search"
    Params = Params
    Result = Result
    Settings = Settings
    service = "searxng"
    examples = (
        'search the web for <cheap flights to Rome>',
        'google <how to fix a leaking tap>',
        'look up <the best way to clean a cast iron pan> online',
        'search for <vegetarian lasagna recipes>',
        'find out online <how tall the Eiffel Tower is>',
        'search the internet for <the opening hours of the museum>',
    )
    sentences = (
        "(search|look up|google) [the web|online|the internet] for {query}",
        "(search|look up|google) {query} (online|on the web|on the internet)",
        "search {url} for {query}",
        "find {query} (online|on the web|on the internet)",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        site = site_of(params.url)
        query = params.query if site is None else f"{params.query} site:{site}"
        headers = {}
        key = env.api_key()
        if key:
            headers["Authorization"] = f"Bearer {key}"
        resp = env.http().get(f"{env.url()}/search", headers=headers,
                              params={"q": query, "format": "json", "pageno": 1,
                                      "language": s.language, "categories": s.categories})
        wire = parse_wire(_SearxResponse, resp.json(), "SearXNG")
        hits = [Hit(title=h.title, url=h.url, snippet=(h.content or "")[:500], source=h.engine or "searxng")
                for h in wire.results if _on_site(h.url, site)]
        answers = [a for a in (a if isinstance(a, str) else a.answer for a in wire.answers) if a]
        failed = wire.failed_engines()
        if not hits and not answers and failed:  # nothing found because nothing could search
            raise SkillFailure(ResultCode.UNAVAILABLE, f"every search engine failed ({', '.join(failed[:5])})",
                               reason="engines_failed", unresponsive_engines=failed)
        return _checked(Result(query=params.query, site=site, hits=hits[: s.max_results], answers=answers,
                               unresponsive_engines=failed))

    def offline(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        site = site_of(params.url)
        wanted = tokens(params.query)
        scored: list[tuple[float, int, Hit]] = []
        for order, (hit, title, text) in enumerate(_corpus(env)):
            if not _on_site(hit.url, site):
                continue
            t_title, t_text = tokens(title), tokens(text)
            score = 2.0 * len(wanted & t_title) + len(wanted & t_text)
            if score > 0:
                scored.append((-score, order, hit))
        scored.sort(key=lambda item: (item[0], item[1]))
        return _checked(Result(query=params.query, site=site, hits=[h for _, _, h in scored[: s.max_results]],
                               answers=[]))

    def result_message(self, result: Result) -> str:
        if result.answers:
            return sentences_within(result.answers[0])
        top = result.hits[0]
        lead = f"The top result is {top.title}"
        snippet = sentences_within(top.snippet, max(60, BUDGET - len(lead) - 2))
        return f"{lead}: {snippet}" if snippet else f"{lead}."


def _checked(result: Result) -> Result:
    """An empty search is NOT_FOUND, not an OK with nothing in it."""
    if not result.hits and not result.answers:
        where = f" on {result.site}" if result.site else ""
        raise SkillFailure(ResultCode.NOT_FOUND, f"no results for {result.query!r}{where}", reason="no_results",
                           query=result.query, site=result.site)
    return result


def _corpus(env: ToolEnv) -> list[tuple[Hit, str, str]]:
    """Every offline document as (hit, title, searchable text)."""
    docs: list[tuple[Hit, str, str]] = []
    for page in env.data("web")["pages"]:
        docs.append((Hit(title=page["title"], url=page["url"], snippet=page["text"], source="offline"),
                     page["title"], page["text"]))
    for item in env.data("checklists")["checklists"]:
        steps = "; ".join(f"{i}. {t}" for i, t in enumerate(item["items"], 1))
        title = f"Checklist: {item['name']}"
        slug = item["name"].replace(" ", "-")
        docs.append((Hit(title=title, url=f"offline://checklists/{slug}", snippet=steps, source="offline"),
                     f"{title} {' '.join(item.get('aliases', []))}", steps))
    for art in env.data("encyclopedia")["articles"]:
        docs.append((Hit(title=art["title"], url=f"offline://encyclopedia/{art['title'].replace(' ', '_')}",
                         snippet=art["extract"], source="offline"),
                     f"{art['title']} {' '.join(art.get('aliases', []))}", art["extract"]))
    return docs


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(WebSearch())
