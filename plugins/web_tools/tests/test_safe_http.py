"""The hardened HTTP client on its own, against the loopback server."""

from __future__ import annotations

import socket
import time

import pytest
from pytest_httpserver import HTTPServer
from werkzeug import Request, Response

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillCancelled
from omniact_sdk.skills import CancelToken
from omniact_web_tools import safe_http
from omniact_sdk.errors import SkillFailure
from omniact_web_tools.safe_http import HttpPolicy, Origin, SafeHttpClient, redact

FAST = HttpPolicy(connect_timeout_s=0.5, timeout_s=0.5, max_bytes=4096, retries=2, backoff_s=0.01)


def client(server: HTTPServer, policy: HttpPolicy = FAST, **kw) -> SafeHttpClient:
    return SafeHttpClient(policy, [server.url_for("/")], **kw)


def fails(fn, code: ResultCode, reason: str) -> SkillFailure:
    with pytest.raises(SkillFailure) as info:
        fn()
    assert (info.value.code, info.value.data["reason"]) == (code, reason), info.value.message
    return info.value


def test_plain_get_sends_identity_encoding_and_user_agent(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/a", headers={"Accept-Encoding": "identity"}).respond_with_json({"ok": 1})
    resp = client(httpserver).get(httpserver.url_for("/a"), params={"q": "x y", "skip": None})
    assert resp.status == 200 and resp.json() == {"ok": 1}
    req = httpserver.log[0][0]
    assert req.args.to_dict() == {"q": "x y"} and req.headers["User-Agent"].startswith("omniact-web-tools/")


def test_same_origin_redirect_is_followed_other_origins_are_not(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/old").respond_with_data("", status=301, headers={"Location": "/new"})
    httpserver.expect_request("/new").respond_with_json({"here": True})
    assert client(httpserver).get(httpserver.url_for("/old")).json() == {"here": True}
    # Same host, another port: another origin, refused.
    other = f"http://127.0.0.1:{httpserver.port + 1}/x"
    httpserver.expect_request("/hop").respond_with_data("", status=307, headers={"Location": other})
    fails(lambda: client(httpserver).get(httpserver.url_for("/hop")), ResultCode.REJECTED, "redirect_refused")
    httpserver.expect_request("/meta").respond_with_data("", status=302, headers={"Location": "http://169.254.169.254/"})
    fails(lambda: client(httpserver).get(httpserver.url_for("/meta")), ResultCode.REJECTED, "redirect_refused")


def test_redirect_loop_is_cut(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/loop").respond_with_data("", status=302, headers={"Location": "/loop"})
    fails(lambda: client(httpserver).get(httpserver.url_for("/loop")), ResultCode.UNAVAILABLE, "redirect_loop")
    assert len(httpserver.log) == FAST.max_redirects + 1


def test_only_configured_origins_are_requested(httpserver: HTTPServer) -> None:
    c = client(httpserver)
    fails(lambda: c.get(f"http://127.0.0.1:{httpserver.port + 1}/"), ResultCode.REJECTED, "host_refused")
    fails(lambda: c.get("file:///etc/passwd"), ResultCode.REJECTED, "bad_url")
    assert httpserver.log == []


def test_public_name_resolving_to_a_private_address_is_refused(httpserver: HTTPServer,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    # DNS rebinding: a public-looking name that answers with a loopback address.
    # No DNS server exists here, so the resolver's answer is the one stand-in.
    real = socket.getaddrinfo

    def rebinding(host, port, *a, **k):
        return real("127.0.0.1", port, *a, **k) if host == "api.example.com" else real(host, port, *a, **k)

    monkeypatch.setattr(safe_http.socket, "getaddrinfo", rebinding)
    httpserver.expect_request("/v").respond_with_json({"v": 1})
    url = f"http://api.example.com:{httpserver.port}/v"
    fails(lambda: SafeHttpClient(FAST, [url]).get(url), ResultCode.REJECTED, "private_address")
    assert httpserver.log == []
    # The deployment can say the service is on its own network.
    allowed = HttpPolicy(**{**FAST.__dict__, "allow_private": True})
    assert SafeHttpClient(allowed, [url]).get(url).json() == {"v": 1}
    assert httpserver.log[0][0].headers["Host"] == f"api.example.com:{httpserver.port}"


def test_streamed_body_over_the_cap_is_cut(httpserver: HTTPServer) -> None:
    def stream(_req: Request) -> Response:
        return Response((b"x" * 1024 for _ in range(20)), content_type="application/json")  # chunked, no length

    httpserver.expect_request("/big").respond_with_handler(stream)
    fails(lambda: client(httpserver).get(httpserver.url_for("/big")), ResultCode.REJECTED, "too_large")


def test_slow_drip_hits_the_read_budget(httpserver: HTTPServer) -> None:
    def drip(_req: Request) -> Response:
        def body():
            for _ in range(12):
                time.sleep(0.1)  # each read is quick; the whole body is not
                yield b"."
        return Response(body(), content_type="text/plain")

    httpserver.expect_request("/drip").respond_with_handler(drip)
    policy = HttpPolicy(**{**FAST.__dict__, "retries": 0})
    started = time.monotonic()
    fails(lambda: client(httpserver, policy).get(httpserver.url_for("/drip")), ResultCode.TIMEOUT, "timeout")
    assert time.monotonic() - started < 1.0


def test_get_is_retried_after_5xx_and_429(httpserver: HTTPServer) -> None:
    httpserver.expect_ordered_request("/flaky").respond_with_data("busy", status=503)
    httpserver.expect_ordered_request("/flaky").respond_with_data("slow down", status=429, headers={"Retry-After": "0"})
    httpserver.expect_ordered_request("/flaky").respond_with_json({"third": "time lucky"})
    assert client(httpserver).get(httpserver.url_for("/flaky")).json() == {"third": "time lucky"}
    assert len(httpserver.log) == 3


def test_post_is_never_retried(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/pub", method="POST").respond_with_data("busy", status=503)
    fails(lambda: client(httpserver).request("POST", httpserver.url_for("/pub"), body=b"hi"),
          ResultCode.UNAVAILABLE, "http_status")
    assert len(httpserver.log) == 1


def test_post_redirect_is_not_resent(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/pub", method="POST").respond_with_data("", status=307, headers={"Location": "/pub2"})
    fails(lambda: client(httpserver).request("POST", httpserver.url_for("/pub"), body=b"hi"),
          ResultCode.FAILED, "redirect_refused")
    assert len(httpserver.log) == 1


def test_connection_refused_is_unavailable() -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}/"
    fails(lambda: SafeHttpClient(FAST, [url]).get(url), ResultCode.UNAVAILABLE, "connect_failed")


def test_cancellation_stops_before_the_next_attempt(httpserver: HTTPServer) -> None:
    token = CancelToken()
    token.cancel("user said stop")
    with pytest.raises(SkillCancelled):
        client(httpserver, cancel=token).get(httpserver.url_for("/x"))
    assert httpserver.log == []


def test_deadline_bounds_retries(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/down").respond_with_data("", status=500)
    slow_backoff = HttpPolicy(**{**FAST.__dict__, "retries": 5, "backoff_s": 1.0})
    started = time.monotonic()
    fails(lambda: client(httpserver, slow_backoff, deadline=time.monotonic() + 0.5).get(httpserver.url_for("/down")),
          ResultCode.UNAVAILABLE, "http_status")
    assert time.monotonic() - started < 0.5 and len(httpserver.log) == 1


def test_bad_json_and_charset(httpserver: HTTPServer) -> None:
    httpserver.expect_request("/latin").respond_with_data("caf\xe9".encode("latin-1"),
                                                          content_type="text/plain; charset=latin-1")
    httpserver.expect_request("/bad").respond_with_data("{nope", content_type="application/json")
    assert client(httpserver).get(httpserver.url_for("/latin")).text() == "café"
    fails(lambda: client(httpserver).get(httpserver.url_for("/bad")).json(), ResultCode.FAILED, "bad_body")


def test_redact_and_origin() -> None:
    assert redact("https://u:p@api.example.com:8443/v1/x?apikey=SECRET#f") == "https://api.example.com:8443/v1/x"
    assert str(Origin.of("HTTP://LOCALHOST/x")) == "http://localhost:80"
    for bad in ("ftp://x/", "http:///nohost", "javascript:alert(1)"):
        with pytest.raises(ValueError):
            Origin.of(bad)
