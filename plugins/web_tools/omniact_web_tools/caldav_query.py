"""CalDAV ``calendar-query`` REPORTs (RFC 4791 §7.8) with a time range, through
the ``caldav`` package, every byte of it sent by :class:`SafeHttpClient`.

``caldav`` builds the request and parses the multistatus answer; its HTTP session
is replaced by :class:`SafeSession`, so the SSRF guard, the size cap, the
call's deadline and cancellation hold for CalDAV as for every other tool.
Recurrences are expanded here (:mod:`.ics`), not by the server, so an ICS URL
and a CalDAV collection give the same answer for the same calendar.
"""

from __future__ import annotations

from datetime import datetime
from email.message import Message
from typing import Any, Mapping, Optional

from .safe_http import SafeHttpClient

__all__ = ["SafeSession", "query_calendar"]


class _Response:
    """The part of a requests/niquests ``Response`` that caldav reads."""

    def __init__(self, status: int, headers: Message, body: bytes, url: str) -> None:
        self.status_code = status
        self.headers = headers  # email.message.Message: case-insensitive ``get``
        self.content = body
        self.text = body.decode("utf-8", errors="replace")
        self.reason = ""
        self.url = url


class SafeSession:
    """Stands in for caldav's HTTP session: ``request()`` goes through the safe client.

    Auth comes from the headers the caller gave the client (Basic or Bearer);
    caldav's own auth objects are not used, so it never negotiates a weaker one.
    """

    def __init__(self, http: SafeHttpClient) -> None:
        self.http = http

    def request(self, method: str, url: str, data: Any = None, headers: Optional[Mapping[str, str]] = None,
                **_ignored: Any) -> _Response:
        body = data.encode("utf-8") if isinstance(data, str) else data
        resp = self.http.request(method, url, headers={k: str(v) for k, v in (headers or {}).items()},
                                 body=body or None)
        return _Response(resp.status, resp.headers, resp.body, resp.url)

    def close(self) -> None:
        """Nothing to close: each request has its own connection."""


def query_calendar(http: SafeHttpClient, url: str, start: datetime, end: datetime,
                   headers: Mapping[str, str]) -> list[tuple[str, bytes]]:
    """(href, body) of the calendar objects of the collection at ``url`` with an
    event in ``[start, end)``, unexpanded (one VCALENDAR each, overrides included)."""
    from caldav import DAVClient  # optional extra: imported only when CalDAV is configured

    client = DAVClient(url=url, headers=dict(headers), enable_rfc6764=False, features=None)
    client.session = SafeSession(http)  # type: ignore[assignment]
    calendar = client.calendar(url=url)
    # post_filter=False: the window is applied again when the objects are expanded (ics.py),
    # so caldav need not expand every series client-side a second time.
    found = calendar.search(start=start, end=end, event=True, expand=False, post_filter=False)
    return [(str(obj.url), obj.data.encode("utf-8") if isinstance(obj.data, str) else obj.data) for obj in found]
