"""RSS 2.0, RSS 1.0 (RDF), Atom (and the odd broken feed) to a list of headlines,
through ``feedparser``, made safe by ``defusedxml``.

* Safety: the document is first read by defusedxml, which refuses entity
  declarations and external references (XML bombs, XXE); a DOCTYPE without them
  (old Netscape RSS 0.91) is fine. feedparser gets the bytes in a BytesIO, so it
  never fetches anything itself.
* Tolerance: feedparser reads what the standards allow and much they do not
  (wrong encodings, unclosed tags); a feed it cannot make sense of is a FeedError.
* Meaning: relative links resolve against ``xml:base`` and the feed's own URL;
  ``type="html"`` titles and summaries become plain text; an entry with only
  ``rel="self"`` (or only an ``id`` URL) still gets a link; every date is
  ISO 8601 in UTC.
"""

from __future__ import annotations

import calendar
import io
import re
import xml.sax
from dataclasses import dataclass
from datetime import datetime, timezone
from html import unescape
from typing import Any, Optional
from urllib.parse import urljoin

__all__ = ["FeedError", "Headline", "parse_feed"]

_TAG = re.compile(r"<[^>]+>")
_SUMMARY_CHARS = 300


class FeedError(ValueError):
    """Not a feed this parser can read."""


@dataclass(frozen=True)
class Headline:
    title: str
    link: Optional[str]
    published: Optional[str]  # ISO 8601, UTC
    summary: Optional[str]


def _refuse_entities(data: bytes) -> None:
    import defusedxml.ElementTree as SafeET
    from defusedxml import DefusedXmlException

    try:
        SafeET.fromstring(data, forbid_dtd=False, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:  # the message would echo the reference: name only the kind
        raise FeedError(f"feeds with entity declarations or external references are refused "
                        f"({type(exc).__name__})") from None
    except SafeET.ParseError:
        # Not well-formed: feedparser's loose parser may still read it, and it expands
        # no declared entities; a declaration is still refused here.
        if re.search(rb"<!ENTITY", data, re.IGNORECASE):
            raise FeedError("feeds with entity declarations are refused") from None


def _plain(value: str, kind: str = "text/html") -> str:
    """Text a listener can hear: markup removed for HTML content, entities decoded."""
    if "html" in kind:
        value = unescape(_TAG.sub(" ", value))
    return " ".join(value.split())


def _short(text: str, limit: int = _SUMMARY_CHARS) -> Optional[str]:
    if not text:
        return None
    if len(text) <= limit:
        return text
    return text[: limit - 1].rsplit(" ", 1)[0] + "…"


def _date(entry: Any) -> Optional[str]:
    for key in ("published_parsed", "updated_parsed", "created_parsed"):
        parsed = entry.get(key)
        if parsed:  # a UTC struct_time
            return datetime.fromtimestamp(calendar.timegm(parsed), tz=timezone.utc).isoformat()
    return None


def _link(entry: Any, base: str) -> Optional[str]:
    links = entry.get("links") or []
    by_rel: dict[str, str] = {}
    for item in links:
        href = item.get("href")
        if href:
            by_rel.setdefault(item.get("rel", "alternate"), href)
    # feedparser copies an Atom id into ``link`` when there is no alternate link: a
    # "tag:" URI is no link, so a rel="self" link is preferred to it.
    given = str(entry.get("link") or "")
    for href in (by_rel.get("alternate"), given if not given.startswith(("tag:", "urn:")) else "",
                 by_rel.get("self"), *by_rel.values()):
        if href:
            return urljoin(base, href)
    ident = str(entry.get("id") or "")
    return ident if ident.startswith(("http://", "https://")) else None


def parse_feed(data: bytes, url: str = "", content_type: str = "") -> tuple[str, list[Headline]]:
    """The feed's title and its items, in document order; ``url`` is where the
    feed came from (the base for relative links), ``content_type`` its header
    (it may name the charset)."""
    import feedparser

    _refuse_entities(data)
    headers = {k: v for k, v in (("content-location", url), ("content-type", content_type)) if v}
    parsed = feedparser.parse(io.BytesIO(data), response_headers=headers or None,
                              resolve_relative_uris=True, sanitize_html=True)
    if not parsed.get("version") and not parsed.entries:
        reason = parsed.get("bozo_exception")
        raise FeedError(f"not an RSS or Atom feed ({reason})" if reason else "not an RSS or Atom feed")
    feed = parsed.feed
    title = _plain(feed.get("title", ""), feed.get("title_detail", {}).get("type", "text/plain"))
    items = []
    for entry in parsed.entries:
        detail = entry.get("title_detail", {})
        base = detail.get("base") or url
        summary = entry.get("summary") or ""
        kind = entry.get("summary_detail", {}).get("type", "text/html")
        items.append(Headline(_plain(entry.get("title", ""), detail.get("type", "text/plain")), _link(entry, base),
                              _date(entry), _short(_plain(summary, kind))))
    broken = isinstance(parsed.get("bozo_exception"), xml.sax.SAXException)  # not merely a charset quirk
    if broken and not any(i.title for i in items):  # not well-formed, and nothing readable in it
        raise FeedError(f"not a readable feed ({parsed.get('bozo_exception')})")
    return title, items
