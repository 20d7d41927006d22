"""``news_headlines(feed)``: the latest headlines of a configured RSS/Atom feed
(any news site, or Miniflux/FreshRSS exports), or offline data.

``feed`` names a feed from the settings; a URL is never taken from the call.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool
from ..feeds import FeedError, parse_feed
from ..offline import best_match, not_found
from ..settings import ToolSettings, UrlStr
from ..spoken import join_whole


class Params(SkillParams):
    feed: Optional[str] = Field(default=None, max_length=100,
                                description="Which news feed, e.g. 'world', 'tech' or 'local'; empty: the default feed.")


class Headline(ResultModel):
    title: str
    link: Optional[str]
    published: Optional[str]
    summary: Optional[str]


class Result(ResultModel):
    feed: str
    title: str
    headlines: list[Headline]


class Settings(ToolSettings):
    feeds: dict[str, UrlStr] = Field(default_factory=dict, description="feed name -> RSS/Atom URL")
    default_feed: Optional[str] = None
    max_items: int = Field(default=10, ge=1, le=100)

    def endpoints(self) -> list[str]:
        return [*super().endpoints(), *self.feeds.values()]


def _choose(wanted: Optional[str], names: list[str], default: Optional[str]) -> str:
    if not names:
        raise SkillFailure(ResultCode.UNAVAILABLE, "no feeds configured: add [settings.web_tools.news_headlines.feeds]",
                        reason="config")
    if not (wanted or "").strip():
        return default if default in names else names[0]
    key = best_match(wanted or "", {n: [] for n in names})
    if key is None:
        raise not_found("news feed", wanted or "", names)
    return key


class NewsHeadlines(WebTool):
    """The latest news headlines from a feed (world, tech, local, ...)."""

    name = "news_headlines"
    informational = True
    Params = Params
    Result = Result
    Settings = Settings
    service = "rss"
    examples = (
        "what's in the news",
        'read me the headlines',
        'any news today',
        "what's happening in the world",
        'latest tech news',
        'give me the local news',
        "what are today's top stories",
    )
    sentences = (
        "(what is|what's) [in] the news [today]",
        "(read|tell) me the [latest] (news|headlines)",
        "(read|tell) me the [latest] {feed} (news|headlines)",
        "(what is|what's) new in {feed}",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        name = _choose(params.feed, list(s.feeds), s.default_feed)
        resp = env.http().get(s.feeds[name], headers={"Accept": "application/rss+xml, application/atom+xml, application/xml;q=0.9, */*;q=0.5"})
        try:
            title, items = parse_feed(resp.body, s.feeds[name], resp.headers.get("Content-Type", ""))
        except FeedError as exc:
            raise SkillFailure(ResultCode.FAILED, f"{resp.url} is not a usable feed: {exc}", reason="bad_body") from None
        heads = [Headline(title=h.title, link=h.link, published=h.published, summary=h.summary) for h in items if h.title]
        if not heads:  # a feed that answered with nothing to read is not an OK
            raise SkillFailure(ResultCode.NOT_FOUND, f"the {name} feed ({resp.url}) has no headlines right now",
                               reason="empty_feed", feed=name)
        return Result(feed=name, title=title or name, headlines=heads[: s.max_items])

    def offline(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        data = env.data("news")
        name = _choose(params.feed, list(data["feeds"]), s.default_feed or data.get("default"))
        feed = data["feeds"][name]
        return Result(feed=name, title=feed["title"], headlines=[Headline(**h) for h in feed["items"][: s.max_items]])

    def result_message(self, result: Result) -> str:
        if not result.headlines:
            return f"There are no headlines in {result.title}."
        titles = [h.title.rstrip(".") for h in result.headlines[:5]]
        return join_whole(titles, lead=f"The latest from {result.title}: ", sep="; ") + "."


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(NewsHeadlines())
