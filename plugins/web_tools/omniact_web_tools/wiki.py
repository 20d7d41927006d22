"""The three ways a wiki gives the lead of an article, and which one a base URL offers.

* ``wikimedia``: ``{base}/api/rest_v1/page/summary/{title}`` (RESTBase / the
  Wikimedia REST API: Wikipedia and the other Wikimedia sites only);
* ``action``: MediaWiki's Action API, ``{base}{script}/api.php?action=query&prop=extracts``
  (needs the TextExtracts extension, which Wikipedia has and a plain install lacks);
* ``rest``: MediaWiki core's REST API, ``{base}{script}/rest.php/v1/page/{title}/with_html``
  (MediaWiki >= 1.35), the lead taken from the page's HTML.

:func:`detect` tries them in that order once per base URL: the Wikimedia path
first (one request when it is Wikipedia), then ``api.php`` siteinfo under the
usual script paths, which says whether TextExtracts is installed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from html import unescape
from html.parser import HTMLParser
from typing import Any, Optional
from urllib.parse import unquote

__all__ = ["WikiApi", "lead_text", "redirect_target", "siteinfo_api"]

#: Where ``api.php`` usually lives below the wiki's host: "" (``/api.php``) or "/w" (Wikimedia, Debian).
SCRIPT_PATHS = ("/w", "")


@dataclass(frozen=True)
class WikiApi:
    kind: str  # wikimedia | action | rest
    script_url: str  # base + script path ("" for wikimedia)
    article_url: Optional[str] = None  # "https://host/wiki/$1": how a title becomes a page URL
    generator: Optional[str] = None  # "MediaWiki 1.39.10"


def siteinfo_api(script_url: str, info: Any) -> Optional[WikiApi]:
    """The API a MediaWiki siteinfo answer (``meta=siteinfo&siprop=general|extensions``) implies."""
    if not isinstance(info, dict) or not isinstance(info.get("query"), dict):
        return None
    query = info["query"]
    general = query.get("general") if isinstance(query.get("general"), dict) else {}
    if not general:
        return None
    extensions = query.get("extensions") if isinstance(query.get("extensions"), list) else []
    names = {str(e.get("name", "")) for e in extensions if isinstance(e, dict)}
    server = str(general.get("server", ""))
    server = ("http:" + server) if server.startswith("//") else server
    article = f"{server}{general['articlepath']}" if server and general.get("articlepath") else None
    kind = "action" if "TextExtracts" in names else "rest"
    return WikiApi(kind, script_url, article, general.get("generator"))


_REDIRECT = re.compile(r'<link\b(?=[^>]*\brel="mw:PageProp/redirect")[^>]*\bhref="\./([^"#]+)', re.IGNORECASE)


def redirect_target(html: str) -> Optional[str]:
    """The page a redirect page points to, from its Parsoid HTML
    (``<link rel="mw:PageProp/redirect" href="./Target">``): MediaWiki 1.39's
    rest.php answers a redirect page with its own HTML, not a 30x."""
    found = _REDIRECT.search(html)
    return unquote(unescape(found.group(1))).replace("_", " ") if found else None


class _Lead(HTMLParser):
    """The text of the paragraphs before the first heading of an article's HTML,
    without references, infobox tables, styles or hatnotes."""

    _SKIP = {"table", "style", "script", "sup", "figure", "math"}

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.paragraphs: list[str] = []
        self._in_p = False
        self._skip_tag: Optional[str] = None  # the element being skipped, counted by nesting
        self._skip_depth = 0
        self._done = False  # a heading ends the lead
        self._buf: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, Optional[str]]]) -> None:
        if self._skip_tag is not None:
            self._skip_depth += tag == self._skip_tag
            return
        classes = dict(attrs).get("class") or ""
        if tag in self._SKIP or "hatnote" in classes or "reference" in classes:
            self._skip_tag, self._skip_depth = tag, 1
        elif tag == "p":
            self._in_p, self._buf = True, []
        elif tag in ("h1", "h2", "h3") and self.paragraphs:
            self._done = True

    def handle_endtag(self, tag: str) -> None:
        if self._skip_tag is not None:
            if tag == self._skip_tag:
                self._skip_depth -= 1
                if self._skip_depth == 0:
                    self._skip_tag = None
            return
        if tag == "p" and self._in_p:
            self._in_p = False
            text = " ".join("".join(self._buf).split())
            if text and not self._done:
                self.paragraphs.append(text)

    def handle_data(self, data: str) -> None:
        if self._in_p and self._skip_tag is None:
            self._buf.append(data)


def lead_text(html: str, limit: int = 1200) -> str:
    """The lead paragraphs of an article as plain text (whole sentences up to ``limit``)."""
    parser = _Lead()
    parser.feed(html)
    parser.close()
    out = ""
    for para in parser.paragraphs:
        joined = f"{out}\n{para}" if out else para
        if out and len(joined) > limit:
            break
        out = joined
    return out
