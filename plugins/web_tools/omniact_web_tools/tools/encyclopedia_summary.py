"""``encyclopedia_summary(title)``: the lead of an encyclopedia article from the
Wikipedia REST API (``/api/rest_v1/page/summary/<title>``; also served by
self-hosted MediaWiki with RESTBase), or offline data."""

from __future__ import annotations

from typing import Any, Callable, Optional
from urllib.parse import quote

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, not_found
from ..settings import ToolSettings, UrlStr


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
    service = "wikipedia"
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
        path = quote(params.title.strip().replace(" ", "_"), safe="")
        resp = env.http().get(f"{env.url()}/api/rest_v1/page/summary/{path}", params={"redirect": "true"},
                              headers={"Accept": "application/json"})
        page = parse_wire(_Summary, resp.json(), "Wikipedia")
        if page.type not in ("standard", "disambiguation"):
            raise SkillFailure(ResultCode.NOT_FOUND, f"no article called {params.title!r} ({page.type})", reason="not_found")
        url = (page.content_urls.desktop or {}).get("page") if page.content_urls else None
        return Result(title=page.title, description=page.description, extract=page.extract,
                      url=url if isinstance(url, str) else None, kind=page.type)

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
            return f"{result.title!r} is ambiguous; ask with a more specific title. {result.extract[:200]}"
        lead = f"{result.title} ({result.description})" if result.description else result.title
        return f"{lead}: {result.extract[:400]}"


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(EncyclopediaSummary())
