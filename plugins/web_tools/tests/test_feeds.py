"""news_headlines on feeds shaped like real ones: an RSS 2.0 news site (CDATA,
dc:creator, RFC 822 dates in several offsets), an RSS 1.0 (RDF) feed with dc:date,
an Atom blog (xml:base, relative links, type="html" titles, an entry with only
rel="self", RFC 3339 dates with offsets), an old Netscape RSS 0.91 with a
DOCTYPE, and a sloppy one; every answer checked against what feedparser reads."""

from __future__ import annotations

from typing import Any

import pytest
from pytest_httpserver import HTTPServer

from omniact_sdk.actions import ResultCode

RSS2 = b"""<?xml version="1.0" encoding="UTF-8"?>
<rss version="2.0" xmlns:content="http://purl.org/rss/1.0/modules/content/" xmlns:dc="http://purl.org/dc/elements/1.1/"
 xmlns:atom="http://www.w3.org/2005/Atom">
<channel>
 <title>City Gazette &#8211; Local</title>
 <atom:link href="https://gazette.example.org/local/feed/" rel="self" type="application/rss+xml"/>
 <link>https://gazette.example.org/local</link>
 <description>Local news</description>
 <lastBuildDate>Sun, 13 Dec 2026 07:02:11 +0000</lastBuildDate>
 <item>
  <title>Council approves the new tram line to the harbour after a two-year debate over costs and routes</title>
  <link>https://gazette.example.org/local/2026/12/13/tram-line/</link>
  <dc:creator><![CDATA[Mira Jansen]]></dc:creator>
  <pubDate>Sun, 13 Dec 2026 08:30:00 +0100</pubDate>
  <guid isPermaLink="false">https://gazette.example.org/?p=48213</guid>
  <description><![CDATA[<p>The council voted 31 to 12 &amp; the works start in <strong>spring</strong>.</p>]]></description>
  <content:encoded><![CDATA[<p>Long text</p>]]></content:encoded>
 </item>
 <item>
  <title>Christmas market opens</title>
  <link>https://gazette.example.org/local/2026/12/12/market/</link>
  <pubDate>Sat, 12 Dec 2026 17:00:00 EST</pubDate>
 </item>
</channel>
</rss>"""

RSS1 = b"""<?xml version="1.0" encoding="utf-8"?>
<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#" xmlns="http://purl.org/rss/1.0/"
 xmlns:dc="http://purl.org/dc/elements/1.1/">
 <channel rdf:about="https://science.example.net/">
  <title>Science Daily Notes</title><link>https://science.example.net/</link><description>Notes</description>
  <items><rdf:Seq><rdf:li rdf:resource="https://science.example.net/a"/></rdf:Seq></items>
 </channel>
 <item rdf:about="https://science.example.net/a">
  <title>Bees recognise faces</title><link>https://science.example.net/a</link>
  <description>Honeybees can learn human faces.</description><dc:date>2026-12-12T22:15:00+01:00</dc:date>
 </item>
</rdf:RDF>"""

ATOM = b"""<?xml version="1.0" encoding="utf-8"?>
<feed xmlns="http://www.w3.org/2005/Atom" xml:base="https://blog.example.com/python/">
 <title type="text">Snake bytes</title>
 <link rel="self" href="https://blog.example.com/python/atom.xml"/>
 <id>tag:blog.example.com,2026:python</id>
 <updated>2026-12-13T06:00:00+01:00</updated>
 <entry>
  <title type="html">Tips &amp;amp; tricks for &lt;code&gt;asyncio&lt;/code&gt;</title>
  <link rel="alternate" type="text/html" href="posts/asyncio-tips.html"/>
  <id>tag:blog.example.com,2026:1</id>
  <published>2026-12-13T06:00:00+01:00</published><updated>2026-12-13T06:30:00+01:00</updated>
  <summary type="html">&lt;p&gt;Five &lt;em&gt;patterns&lt;/em&gt; worth knowing.&lt;/p&gt;</summary>
 </entry>
 <entry xml:base="/archive/">
  <title>Release notes</title>
  <link rel="self" href="2026/release-notes.atom"/>
  <id>tag:blog.example.com,2026:2</id>
  <updated>2026-12-12T10:00:00Z</updated>
  <content type="xhtml"><div xmlns="http://www.w3.org/1999/xhtml"><p>What changed.</p></div></content>
 </entry>
 <entry>
  <title>Only an id</title>
  <id>https://blog.example.com/python/posts/only-id.html</id>
  <updated>2026-12-11T10:00:00-05:00</updated>
 </entry>
</feed>"""

RSS091 = b"""<?xml version="1.0" encoding="ISO-8859-1"?>
<!DOCTYPE rss PUBLIC "-//Netscape Communications//DTD RSS 0.91//EN" "http://my.netscape.com/publish/formats/rss-0.91.dtd">
<rss version="0.91"><channel><title>Old \xdcbersicht</title><link>http://old.example.de/</link>
<description>alt</description><language>de</language>
<item><title>M\xfcnchen baut</title><link>http://old.example.de/1</link></item></channel></rss>"""

SLOPPY = b"""<rss version="2.0"><channel><title>Sloppy & co</title>
<item><title>Unescaped & ampersand</title><link>https://sloppy.example.com/1</link>
<pubDate>13 Dec 2026 09:00:00 GMT</pubDate></item></channel></rss>"""

FEEDS = {"local": ("/local.rss", RSS2, "application/rss+xml"), "science": ("/science.rdf", RSS1, "application/rdf+xml"),
         "python": ("/python/atom.xml", ATOM, "application/atom+xml"),
         "old": ("/old.rss", RSS091, "text/xml; charset=iso-8859-1"), "sloppy": ("/sloppy.rss", SLOPPY, "text/xml")}


def _settings(server: HTTPServer) -> dict[str, Any]:
    return {"provider": "http", "timeout_s": 2, "retries": 0,
            "news_headlines": {"feeds": {n: server.url_for(path) for n, (path, _, _) in FEEDS.items()}}}


@pytest.fixture
def feeds(httpserver: HTTPServer) -> HTTPServer:
    for path, body, kind in FEEDS.values():
        httpserver.expect_request(path).respond_with_data(body, content_type=kind)
    return httpserver


def _heads(call, server: HTTPServer, feed: str) -> Any:
    r = call("news_headlines", {"feed": feed}, _settings(server))
    assert r.code is ResultCode.OK, r.message
    return r


def test_rss2_news_site(feeds, call) -> None:
    r = _heads(call, feeds, "local")
    first, second = r.data["headlines"]
    assert r.data["title"] == "City Gazette – Local"
    assert first["published"] == "2026-12-13T07:30:00+00:00" and second["published"] == "2026-12-12T22:00:00+00:00"
    assert first["summary"] == "The council voted 31 to 12 & the works start in spring ."
    # The whole title is spoken, never cut mid-word.
    assert r.message == ("The latest from City Gazette – Local: Council approves the new tram line to the harbour "
                         "after a two-year debate over costs and routes and Christmas market opens.")


def test_rss1_rdf(feeds, call) -> None:
    h = _heads(call, feeds, "science").data["headlines"]
    assert h == [{"title": "Bees recognise faces", "link": "https://science.example.net/a",
                  "published": "2026-12-12T21:15:00+00:00", "summary": "Honeybees can learn human faces."}]


def test_atom_xml_base_html_titles_self_links_and_dates(feeds, call) -> None:
    h = _heads(call, feeds, "python").data["headlines"]
    assert [x["title"] for x in h] == ["Tips & tricks for asyncio", "Release notes", "Only an id"]
    assert [x["link"] for x in h] == ["https://blog.example.com/python/posts/asyncio-tips.html",
                                      "https://blog.example.com/archive/2026/release-notes.atom",
                                      "https://blog.example.com/python/posts/only-id.html"]
    assert [x["published"] for x in h] == ["2026-12-13T05:00:00+00:00", "2026-12-12T10:00:00+00:00",
                                           "2026-12-11T15:00:00+00:00"]
    assert h[0]["summary"] == "Five patterns worth knowing." and h[1]["summary"] == "What changed."


def test_old_rss_with_a_doctype_and_latin1(feeds, call) -> None:
    h = _heads(call, feeds, "old").data["headlines"]
    assert [x["title"] for x in h] == ["München baut"]


def test_sloppy_feed_is_still_read(feeds, call) -> None:
    h = _heads(call, feeds, "sloppy").data["headlines"]
    assert [(x["title"], x["published"]) for x in h] == [("Unescaped & ampersand", "2026-12-13T09:00:00+00:00")]


def test_the_same_as_feedparser_reads(feeds, call) -> None:
    import feedparser

    for name, (path, body, _) in FEEDS.items():
        ours = [x["title"] for x in _heads(call, feeds, name).data["headlines"]]
        reference = [e.title for e in feedparser.parse(body).entries]
        assert len(ours) == len(reference), name
        if name != "python":  # type="html" titles: feedparser keeps the markup, we speak the text
            assert ours == reference, name


def test_empty_feed_and_entity_tricks_are_codes(httpserver: HTTPServer, call) -> None:
    empty = b'<?xml version="1.0"?><rss version="2.0"><channel><title>Quiet</title></channel></rss>'
    xxe = (b'<?xml version="1.0"?><!DOCTYPE rss [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
           b'<rss version="2.0"><channel><title>&x;</title><item><title>a</title></item></channel></rss>')
    httpserver.expect_request("/empty.rss").respond_with_data(empty, content_type="application/rss+xml")
    httpserver.expect_request("/xxe.rss").respond_with_data(xxe, content_type="application/rss+xml")
    settings = {"provider": "http", "retries": 0, "news_headlines": {
        "feeds": {"empty": httpserver.url_for("/empty.rss"), "xxe": httpserver.url_for("/xxe.rss")}}}
    r = call("news_headlines", {"feed": "empty"}, settings)
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "empty_feed")
    r = call("news_headlines", {"feed": "xxe"}, settings)
    assert (r.code, r.data["reason"]) == (ResultCode.FAILED, "bad_body") and "passwd" not in r.model_dump_json()
