"""RSS 2.0, RSS 1.0 (RDF) and Atom feeds to a list of headlines.

Documents with a DOCTYPE are refused: entity declarations are how XML bombs and
external-entity tricks start, and no real feed needs one.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from email.utils import parsedate_to_datetime
from html import unescape
from typing import Optional

__all__ = ["FeedError", "Headline", "parse_feed"]

_ATOM = "{http://www.w3.org/2005/Atom}"
_RSS1 = "{http://purl.org/rss/1.0/}"
_RDF = "{http://www.w3.org/1999/02/22-rdf-syntax-ns#}"
_DC = "{http://purl.org/dc/elements/1.1/}"
_TAG = re.compile(r"<[^>]+>")


class FeedError(ValueError):
    """Not a feed this parser can read."""


@dataclass(frozen=True)
class Headline:
    title: str
    link: Optional[str]
    published: Optional[str]
    summary: Optional[str]


def _text(el: Optional[ET.Element]) -> str:
    return "".join(el.itertext()).strip() if el is not None else ""


def _plain(html: str, limit: int = 300) -> Optional[str]:
    text = " ".join(unescape(_TAG.sub(" ", html)).split())
    if not text:
        return None
    return text if len(text) <= limit else text[: limit - 1].rstrip() + "…"


def _date(value: str) -> Optional[str]:
    value = value.strip()
    if not value:
        return None
    try:
        return parsedate_to_datetime(value).isoformat()  # RFC 822, as RSS uses
    except (TypeError, ValueError, IndexError):
        return value  # Atom's RFC 3339 is already ISO


def parse_feed(data: bytes) -> tuple[str, list[Headline]]:
    """The feed's title and its items, in document order."""
    head = data[:2048].lower()
    if b"<!doctype" in head or b"<!entity" in data.lower():
        raise FeedError("feeds with a DOCTYPE or entity declarations are refused")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise FeedError(f"not well-formed XML ({exc})") from None
    if root.tag == "rss":
        channel = root.find("channel")
        if channel is None:
            raise FeedError("RSS without a <channel>")
        items = [Headline(_text(i.find("title")), _text(i.find("link")) or None,
                          _date(_text(i.find("pubDate")) or _text(i.find(f"{_DC}date"))),
                          _plain(_text(i.find("description"))))
                 for i in channel.findall("item")]
        return _text(channel.find("title")), items
    if root.tag == f"{_ATOM}feed":
        items = []
        for e in root.findall(f"{_ATOM}entry"):
            links = e.findall(f"{_ATOM}link")
            link = next((l.get("href") for l in links if l.get("rel", "alternate") == "alternate"), None)
            items.append(Headline(_text(e.find(f"{_ATOM}title")), link,
                                  _date(_text(e.find(f"{_ATOM}published")) or _text(e.find(f"{_ATOM}updated"))),
                                  _plain(_text(e.find(f"{_ATOM}summary")) or _text(e.find(f"{_ATOM}content")))))
        return _text(root.find(f"{_ATOM}title")), items
    if root.tag == f"{_RDF}RDF":
        items = [Headline(_text(i.find(f"{_RSS1}title")), _text(i.find(f"{_RSS1}link")) or None,
                          _date(_text(i.find(f"{_DC}date"))), _plain(_text(i.find(f"{_RSS1}description"))))
                 for i in root.findall(f"{_RSS1}item")]
        return _text(root.find(f"{_RSS1}channel/{_RSS1}title")), items
    raise FeedError(f"unknown feed format (root element {root.tag!r})")
