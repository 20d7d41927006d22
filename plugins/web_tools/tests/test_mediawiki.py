"""encyclopedia_summary against a real MediaWiki (Debian's 1.39 package, on
SQLite, PHP's built-in server, loopback): the API is detected on a wiki without
and with TextExtracts, wiki redirects are followed, references and later
sections stay out of the lead, a missing page is NOT_FOUND."""

from __future__ import annotations

import json
import urllib.request
from typing import Any, Iterator

import pytest

from omniact_sdk.actions import ResultCode
from omniact_sdk.skills import SkillContext

PAGES = {
    "Umbrella": ("An '''umbrella''' or '''parasol''' is a folding canopy supported by wooden or metal ribs."
                 "<ref>Household handbook, p. 4.</ref> It is usually mounted on a wooden, metal or plastic pole.\n\n"
                 "Umbrellas protect against rain and sunlight.\n\n== History ==\n"
                 "The basic umbrella was invented more than 4,000 years ago.\n\n== References ==\n<references />\n"),
    "Umbrellas": "#REDIRECT [[Umbrella]]\n",
}
LEAD = ("An umbrella or parasol is a folding canopy supported by wooden or metal ribs. "
        "It is usually mounted on a wooden, metal or plastic pole.")


@pytest.fixture(scope="module")
def wikis(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    from omniact_web_tools.testing.mediawiki import missing, running

    reason = missing()
    if reason:
        pytest.skip(reason)
    for pair in running(tmp_path_factory.mktemp("mediawiki"), PAGES):
        yield pair


def _ask(call, wiki: Any, title: str, ctx: Any = None) -> Any:
    return call("encyclopedia_summary", {"title": title}, {"provider": "http", "retries": 0, "timeout_s": 10,
                                                           "encyclopedia_summary": {"base_url": wiki.url}}, ctx=ctx)


def test_it_is_a_real_mediawiki_139(wikis) -> None:
    plain, _ = wikis
    with urllib.request.urlopen(f"{plain.url}/api.php?action=query&meta=siteinfo&format=json&formatversion=2") as r:
        assert json.load(r)["query"]["general"]["generator"].startswith("MediaWiki 1.39")


@pytest.mark.parametrize("which", ["rest.php", "api.php + TextExtracts"])
def test_summary_through_the_detected_api(wikis, call, which: str) -> None:
    wiki = wikis[0] if which == "rest.php" else wikis[1]
    ctx = SkillContext()
    r = _ask(call, wiki, "Umbrella", ctx)
    assert r.code is ResultCode.OK, r.message
    assert r.data["extract"].replace("\n", " ").startswith(LEAD)
    assert "Household handbook" not in r.data["extract"] and "4,000" not in r.data["extract"]
    assert r.data["url"] == f"{wiki.url}/index.php/Umbrella"
    detected = ctx.resources["web_tools.encyclopedia_summary.api"][wiki.url].kind
    assert detected == ("rest" if which == "rest.php" else "action")


@pytest.mark.parametrize("which", [0, 1], ids=["rest.php", "api.php"])
def test_redirect_and_missing_page(wikis, call, which: int) -> None:
    wiki = wikis[which]
    r = _ask(call, wiki, "umbrellas")
    assert (r.code, r.data["title"]) == (ResultCode.OK, "Umbrella"), r.message
    r = _ask(call, wiki, "No such page")
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "not_found"), r.message
