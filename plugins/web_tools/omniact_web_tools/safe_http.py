"""A small hardened HTTP client on the standard library's ``http.client``.

Why not ``urllib.request``: it follows redirects to any host and resolves the
host name twice (once to check, once to connect), which leaves room for SSRF and
DNS rebinding. Here every request:

* goes only to an origin (scheme, host, port) taken from configuration, also
  after a redirect;
* connects to the address it checked: a host that resolves to a private,
  loopback or link-local address is refused unless the configured host itself
  is such an address (``127.0.0.1``, ``localhost``, ``192.168.1.5``) or the
  deployment allows private networks;
* has a connect timeout and a wall-clock budget over the whole exchange (the
  socket is shut down when it runs out, so a server dripping its headers or
  body a byte at a time cannot stretch it), reads the body in chunks up to a
  size cap, asks for no compression (no decompression bombs);
* is refused once the tool call it belongs to was reported (timed out or
  cancelled): a reported call never acts afterwards;
* is retried with exponential backoff only when it is an idempotent ``GET``.

Every failure is a :class:`~omniact_sdk.errors.SkillFailure` with a result
code; URLs in messages never carry the query string (it may hold an API key).
"""

from __future__ import annotations

import http.client
import ipaddress
import json
import socket
import ssl
import time
from dataclasses import dataclass, field
from email.message import Message
from typing import Any, Iterable, Mapping, Optional
from urllib.parse import urlencode, urljoin, urlsplit

from omniact_sdk.actions import ResultCode
from omniact_sdk.call_scope import check_may_act
from omniact_sdk.deadline import SocketDeadline
from omniact_sdk.errors import SkillCancelled, SkillFailure
from omniact_sdk.skills import CancelToken


__all__ = ["HttpPolicy", "HttpResponse", "Origin", "SafeHttpClient", "redact"]

_REDIRECTS = (301, 302, 303, 307, 308)
_IDEMPOTENT = ("GET", "HEAD")
_CHUNK = 64 * 1024


@dataclass(frozen=True)
class Origin:
    """Scheme, host and port of a URL: the unit of trust for requests."""

    scheme: str
    host: str
    port: int

    @classmethod
    def of(cls, url: str) -> "Origin":
        parts = urlsplit(url)
        scheme = parts.scheme.lower()
        if scheme not in ("http", "https"):
            raise ValueError(f"{redact(url)!r}: only http and https URLs are allowed")
        if not parts.hostname:
            raise ValueError(f"{redact(url)!r}: the URL has no host")
        try:
            port = parts.port or (443 if scheme == "https" else 80)
        except ValueError:
            raise ValueError(f"{redact(url)!r}: the port is not a number") from None
        return cls(scheme, parts.hostname.lower(), port)

    def __str__(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.scheme}://{host}:{self.port}"


def redact(url: str) -> str:
    """The URL without query string, fragment or user info (they may hold secrets)."""
    parts = urlsplit(url)
    host = parts.hostname or ""
    if ":" in host:
        host = f"[{host}]"
    try:
        port = f":{parts.port}" if parts.port else ""
    except ValueError:
        port = ""
    return f"{parts.scheme}://{host}{port}{parts.path}"


def _is_public(ip: ipaddress._BaseAddress) -> bool:
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        ip = ip.ipv4_mapped
    return ip.is_global and not ip.is_multicast


def is_private_host(host: str) -> bool:
    """True for ``localhost`` names and non-public IP literals."""
    host = host.lower().rstrip(".")
    if host == "localhost" or host.endswith(".localhost"):
        return True
    try:
        return not _is_public(ipaddress.ip_address(host))
    except ValueError:
        return False


@dataclass(frozen=True)
class HttpPolicy:
    """Limits applied to every request of one tool call."""

    connect_timeout_s: float = 3.0
    timeout_s: float = 10.0  # budget from sending the request to the last body byte
    max_bytes: int = 1_000_000
    retries: int = 2  # extra attempts, GET only
    backoff_s: float = 0.5  # first retry delay; doubles each time
    max_redirects: int = 3
    allow_private: bool = False  # private addresses for every configured host
    user_agent: str = "omniact-web-tools/0.1 (OmniAct SDK)"


@dataclass
class HttpResponse:
    status: int
    headers: Message
    body: bytes
    url: str  # redacted

    def text(self) -> str:
        charset = self.headers.get_content_charset() or "utf-8"
        try:
            return self.body.decode(charset, errors="replace")
        except LookupError:  # unknown charset name
            return self.body.decode("utf-8", errors="replace")

    def json(self) -> Any:
        """The body as JSON; a body that is not JSON is a FAILED result."""
        try:
            return json.loads(self.text())
        except ValueError as exc:
            raise SkillFailure(ResultCode.FAILED, f"{self.url} did not return valid JSON ({exc.args[0][:80]})",
                            reason="bad_body", status=self.status) from None


class _Retryable(Exception):
    def __init__(self, error: SkillFailure, retry_after: float = 0.0) -> None:
        super().__init__(error.message)
        self.error = error
        self.retry_after = retry_after


class _PinnedHTTPConnection(http.client.HTTPConnection):
    """Connects to the address that passed the checks, not a fresh DNS answer."""

    def __init__(self, host: str, port: int, ip: str, timeout: float) -> None:
        super().__init__(host, port, timeout=timeout)
        self._ip = ip

    def connect(self) -> None:
        self.sock = socket.create_connection((self._ip, self.port), self.timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


class _PinnedHTTPSConnection(_PinnedHTTPConnection):
    default_port = 443

    def __init__(self, host: str, port: int, ip: str, timeout: float, context: ssl.SSLContext) -> None:
        super().__init__(host, port, ip, timeout)
        self._ssl = context

    def connect(self) -> None:
        super().connect()
        self.sock = self._ssl.wrap_socket(self.sock, server_hostname=self.host)


@dataclass
class SafeHttpClient:
    """HTTP for one tool call, limited to the configured origins."""

    policy: HttpPolicy
    allowed: Iterable[str]  # configured base URLs
    cancel: CancelToken = field(default_factory=CancelToken)
    deadline: Optional[float] = None  # time.monotonic(); the caller's overall deadline
    ssl_context: Optional[ssl.SSLContext] = None
    attempts_log: list[str] = field(default_factory=list)  # "GET http://h:p/path -> 200", for tests and debugging

    def __post_init__(self) -> None:
        self._origins: set[Origin] = set()
        self._private_ok: set[str] = set()
        for url in self.allowed:
            origin = Origin.of(url)
            self._origins.add(origin)
            if self.policy.allow_private or is_private_host(origin.host):
                self._private_ok.add(origin.host)

    # -- public API --------------------------------------------------------
    def get(self, url: str, *, params: Optional[Mapping[str, Any]] = None,
            headers: Optional[Mapping[str, str]] = None, accept: tuple[int, ...] = ()) -> HttpResponse:
        return self.request("GET", url, params=params, headers=headers, accept=accept)

    def request(self, method: str, url: str, *, params: Optional[Mapping[str, Any]] = None,
                headers: Optional[Mapping[str, str]] = None, body: Optional[bytes] = None,
                json_body: Any = None, accept: tuple[int, ...] = ()) -> HttpResponse:
        """Send one request (following allowed redirects for GET). Statuses in
        ``accept`` are returned like 2xx instead of becoming errors."""
        method = method.upper()
        hdrs = {"User-Agent": self.policy.user_agent, "Accept": "application/json, */*;q=0.5",
                "Accept-Encoding": "identity"}
        hdrs.update(headers or {})
        if json_body is not None:
            body = json.dumps(json_body).encode("utf-8")
            hdrs.setdefault("Content-Type", "application/json")
        if params:
            query = urlencode({k: v for k, v in params.items() if v is not None}, doseq=True)
            url = f"{url}{'&' if urlsplit(url).query else '?'}{query}"
        attempts = 1 + (max(0, self.policy.retries) if method in _IDEMPOTENT else 0)
        delay = self.policy.backoff_s
        for attempt in range(attempts):
            self._check_cancel()
            try:
                resp = self._follow(method, url, hdrs, body)
                return self._classify(resp, accept)
            except _Retryable as exc:
                pause = max(delay, min(exc.retry_after, 5.0))
                left = self._time_left()
                if attempt == attempts - 1 or (left is not None and left <= pause + 0.05):
                    raise exc.error from None
                if self.cancel.wait(pause):
                    raise SkillCancelled(self.cancel.reason) from None
                delay *= 2
        raise AssertionError("unreachable")  # pragma: no cover

    # -- internals ---------------------------------------------------------
    def _check_cancel(self) -> None:
        if self.cancel.cancelled:
            raise SkillCancelled(self.cancel.reason)

    def _time_left(self) -> Optional[float]:
        return None if self.deadline is None else self.deadline - time.monotonic()

    def _check_origin(self, url: str, *, redirect: bool) -> Origin:
        try:
            origin = Origin.of(url)
        except ValueError as exc:
            raise SkillFailure(ResultCode.REJECTED, str(exc), reason="redirect_refused" if redirect else "bad_url") from None
        if origin not in self._origins:
            allowed = ", ".join(sorted(str(o) for o in self._origins)) or "none"
            if redirect:
                raise SkillFailure(ResultCode.REJECTED,
                                f"refused a redirect to {redact(url)}: only the configured origins are allowed ({allowed})",
                                reason="redirect_refused")
            raise SkillFailure(ResultCode.REJECTED, f"refused {redact(url)}: not a configured origin ({allowed})",
                            reason="host_refused")
        return origin

    def _resolve(self, origin: Origin) -> str:
        try:
            infos = socket.getaddrinfo(origin.host, origin.port, type=socket.SOCK_STREAM)
        except socket.gaierror as exc:
            raise _Retryable(SkillFailure(ResultCode.UNAVAILABLE, f"cannot resolve {origin.host}: {exc.strerror}",
                                       reason="dns")) from None
        for *_, sockaddr in infos:
            ip = sockaddr[0]
            if origin.host not in self._private_ok and not _is_public(ipaddress.ip_address(ip.split("%")[0])):
                raise SkillFailure(ResultCode.REJECTED,
                                f"{origin.host} resolves to the non-public address {ip}; set allow_private = true "
                                "for this tool if that service is on your own network", reason="private_address")
        return infos[0][4][0]

    def _follow(self, method: str, url: str, headers: dict[str, str], body: Optional[bytes]) -> HttpResponse:
        self._check_origin(url, redirect=False)
        for _hop in range(self.policy.max_redirects + 1):
            resp = self._once(method, url, headers, body)
            if resp.status not in _REDIRECTS:
                return resp
            location = resp.headers.get("Location")
            if not location:
                raise SkillFailure(ResultCode.FAILED, f"{resp.url} answered {resp.status} without a Location",
                                reason="redirect_refused", status=resp.status)
            url = urljoin(url, location)
            self._check_origin(url, redirect=True)
            if method not in _IDEMPOTENT:  # re-sending a POST elsewhere could repeat its effect
                raise SkillFailure(ResultCode.FAILED, f"{resp.url} redirected a {method}; set base_url to the final "
                                f"address ({redact(url)})", reason="redirect_refused", status=resp.status)
        raise SkillFailure(ResultCode.UNAVAILABLE, f"more than {self.policy.max_redirects} redirects from {redact(url)}",
                        reason="redirect_loop")

    def _once(self, method: str, url: str, headers: dict[str, str], body: Optional[bytes]) -> HttpResponse:
        origin = Origin.of(url)
        shown = redact(url)
        check_may_act(f"{method} {shown}")  # not even a connection for a call already reported
        ip = self._resolve(origin)
        parts = urlsplit(url)
        target = (parts.path or "/") + (f"?{parts.query}" if parts.query else "")
        left = self._time_left()
        if left is not None and left <= 0:
            raise SkillFailure(ResultCode.TIMEOUT, f"no time left for {shown}", reason="timeout")
        connect_t = self.policy.connect_timeout_s if left is None else min(self.policy.connect_timeout_s, left)
        if origin.scheme == "https":
            ctx = self.ssl_context or ssl.create_default_context()
            conn: http.client.HTTPConnection = _PinnedHTTPSConnection(origin.host, origin.port, ip, connect_t, ctx)
        else:
            conn = _PinnedHTTPConnection(origin.host, origin.port, ip, connect_t)
        try:
            try:
                conn.connect()
            except (TimeoutError, socket.timeout):
                raise _Retryable(SkillFailure(ResultCode.TIMEOUT, f"connecting to {origin} timed out after {connect_t:.1f}s",
                                           reason="timeout")) from None
            except ssl.SSLError as exc:
                raise SkillFailure(ResultCode.UNAVAILABLE, f"TLS with {origin} failed: {exc.reason}", reason="tls") from None
            except OSError as exc:
                raise _Retryable(SkillFailure(ResultCode.UNAVAILABLE, f"cannot connect to {origin}: {exc.strerror or exc}",
                                           reason="connect_failed")) from None
            budget_end = time.monotonic() + self.policy.timeout_s
            if self.deadline is not None:
                budget_end = min(budget_end, self.deadline)
            return self._exchange(conn, method, target, headers, body, shown, budget_end)
        finally:
            conn.close()

    def _exchange(self, conn: http.client.HTTPConnection, method: str, target: str, headers: dict[str, str],
                  body: Optional[bytes], shown: str, budget_end: float) -> HttpResponse:
        sock = conn.sock  # kept: http.client drops conn.sock once a response says "close"
        assert sock is not None
        if budget_end - time.monotonic() <= 0:
            raise _Retryable(SkillFailure(ResultCode.TIMEOUT, f"no time left for {shown}", reason="timeout"))
        check_may_act(f"{method} {shown}")  # the last moment before the request can have an effect
        sock.settimeout(max(0.001, budget_end - time.monotonic()))
        guard = SocketDeadline(sock, budget_end)
        try:
            with guard:
                conn.request(method, target, body=body, headers=headers)
                resp = conn.getresponse()
                length = resp.getheader("Content-Length")
                if length and length.isdigit() and int(length) > self.policy.max_bytes:
                    raise self._too_large(method, shown, resp.status)
                chunks: list[bytes] = []
                size = 0
                while not resp.isclosed():  # it closes itself (and the socket) after the last byte
                    self._check_cancel()
                    chunk = resp.read1(_CHUNK)  # returns what one chunk holds, so cancellation is checked often
                    if not chunk:
                        break
                    size += len(chunk)
                    if size > self.policy.max_bytes:
                        raise self._too_large(method, shown, resp.status)
                    chunks.append(chunk)
                if guard.fired:  # the shut-down socket read as the end of the body
                    raise TimeoutError
        except (TimeoutError, socket.timeout):
            raise self._timed_out(method, shown) from None
        except (http.client.HTTPException, OSError) as exc:
            if guard.fired:
                raise self._timed_out(method, shown) from None
            self.attempts_log.append(f"{method} {shown} -> broken")
            raise _Retryable(SkillFailure(ResultCode.UNAVAILABLE, f"{shown} sent a broken response ({type(exc).__name__})",
                                       reason="bad_response")) from None
        self.attempts_log.append(f"{method} {shown} -> {resp.status}")
        return HttpResponse(resp.status, resp.msg, b"".join(chunks), shown)

    def _timed_out(self, method: str, shown: str) -> "_Retryable":
        self.attempts_log.append(f"{method} {shown} -> timeout")
        return _Retryable(SkillFailure(ResultCode.TIMEOUT, f"{shown} did not answer within {self.policy.timeout_s:.1f}s",
                                       reason="timeout"))

    def _too_large(self, method: str, shown: str, status: int) -> SkillFailure:
        self.attempts_log.append(f"{method} {shown} -> too large")
        return SkillFailure(ResultCode.REJECTED, f"{shown} sent more than {self.policy.max_bytes} bytes; "
                         "raise max_bytes for this tool if that is expected", reason="too_large", status=status)

    def _classify(self, resp: HttpResponse, accept: tuple[int, ...]) -> HttpResponse:
        status = resp.status
        if 200 <= status < 300 or status in accept:
            return resp
        if status == 404:
            raise SkillFailure(ResultCode.NOT_FOUND, f"{resp.url} answered 404 Not Found", reason="not_found", status=404)
        if status in (401, 403):
            raise SkillFailure(ResultCode.REJECTED, f"{resp.url} answered {status}: check the API key setting "
                            "(api_key_env) for this tool", reason="auth", status=status)
        if status == 429 or status >= 500:
            retry_after = resp.headers.get("Retry-After", "")
            err = SkillFailure(ResultCode.UNAVAILABLE, f"{resp.url} answered {status}", reason="http_status", status=status)
            raise _Retryable(err, float(retry_after) if retry_after.isdigit() else 0.0)
        raise SkillFailure(ResultCode.REJECTED, f"{resp.url} answered {status}", reason="http_status", status=status)
