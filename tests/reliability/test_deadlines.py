"""Every timeout is a wall-clock deadline over the whole exchange; every input has
a size cap; a malformed answer is repaired or a clear error, never a crash."""

from __future__ import annotations

import json
import socket
import time
from typing import Any, Callable

import pytest

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.models.errors import ModelError, ModelTimeoutError
from omniact_sdk.models.openai_chat import OpenAIChatClient, user_message

from .conftest import RawServer

DRIP_FOR_S = 20.0  # how long a dripping server would hold a call without a deadline


def _drip_headers(conn: socket.socket) -> None:
    conn.sendall(b"HTTP/1.1 200 OK\r\n")
    end = time.monotonic() + DRIP_FOR_S
    while time.monotonic() < end:
        conn.sendall(b"X")  # one byte of an endless header line, each well within any per-read timeout
        time.sleep(0.1)


def _drip_body(conn: socket.socket) -> None:
    conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: 100000\r\n\r\n")
    end = time.monotonic() + DRIP_FOR_S
    while time.monotonic() < end:
        conn.sendall(b" ")
        time.sleep(0.1)


def _answer(body: bytes, content_type: str = "application/json") -> Callable[[socket.socket], None]:
    def send(conn: socket.socket) -> None:
        conn.sendall(f"HTTP/1.1 200 OK\r\nContent-Type: {content_type}\r\nContent-Length: {len(body)}\r\n"
                     "Connection: close\r\n\r\n".encode() + body)

    return send


def _completion(content: Any, **extra: Any) -> bytes:
    return json.dumps({"choices": [{"message": {"role": "assistant", "content": content},
                                    "finish_reason": "stop"}], **extra}).encode()


def _client(server: RawServer, **kw: Any) -> OpenAIChatClient:
    kw.setdefault("timeout", 1.0)
    kw.setdefault("max_retries", 0)
    return OpenAIChatClient(server.url + "/v1", model="m", response_format="none", **kw)


@pytest.mark.parametrize("drip", [_drip_headers, _drip_body], ids=["headers", "body"])
def test_safe_http_budget_holds_against_a_dripping_server(raw_server: Callable[..., RawServer], drip: Any) -> None:
    from omniact_web_tools.safe_http import HttpPolicy, SafeHttpClient

    server = raw_server(drip)
    client = SafeHttpClient(HttpPolicy(timeout_s=1.0, retries=0), [server.url])
    t0 = time.monotonic()
    with pytest.raises(SkillFailure) as err:
        client.get(server.url + "/slow")
    took = time.monotonic() - t0
    assert err.value.code is ResultCode.TIMEOUT
    assert took < DRIP_FOR_S / 2  # the 1 s budget held (with room for a loaded machine), not the drip


@pytest.mark.parametrize("drip", [_drip_headers, _drip_body], ids=["headers", "body"])
def test_chat_client_timeout_is_a_deadline(raw_server: Callable[..., RawServer], drip: Any) -> None:
    server = raw_server(drip)
    t0 = time.monotonic()
    with pytest.raises(ModelTimeoutError):
        _client(server).chat([user_message("hi")])
    assert time.monotonic() - t0 < DRIP_FOR_S / 2


def test_chat_client_deadline_bounds_the_retries_too(raw_server: Callable[..., RawServer]) -> None:
    server = raw_server(_drip_headers)
    t0 = time.monotonic()
    with pytest.raises(ModelTimeoutError):
        _client(server, timeout=1.0, max_retries=50, backoff=0.01, deadline=2.0).chat([user_message("hi")])
    assert time.monotonic() - t0 < DRIP_FOR_S / 2
    assert len(server.requests) <= 4


def test_chat_client_refuses_a_huge_answer_unread(raw_server: Callable[..., RawServer]) -> None:
    big = _completion("x" * (3 * 1024 * 1024))
    server = raw_server(_answer(big))
    with pytest.raises(ModelError, match="larger than"):
        _client(server, max_response_bytes=1024 * 1024).chat([user_message("hi")])


def test_chat_client_refuses_a_huge_chunked_answer(raw_server: Callable[..., RawServer]) -> None:
    def chunked(conn: socket.socket) -> None:
        conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n")
        piece = b"x" * 65536
        try:
            for _ in range(64):  # 4 MiB, no Content-Length to refuse it by
                conn.sendall(b"%x\r\n%s\r\n" % (len(piece), piece))
            conn.sendall(b"0\r\n\r\n")
        except OSError:
            pass  # the client stopped reading: what it should do

    server = raw_server(chunked)
    with pytest.raises(ModelError, match="larger than"):
        _client(server, max_response_bytes=1024 * 1024).chat([user_message("hi")])


def test_deeply_nested_answer_is_a_clear_error(raw_server: Callable[..., RawServer]) -> None:
    server = raw_server(_answer(b"[" * 200_000 + b"]" * 200_000))
    with pytest.raises(ModelError, match="nested too deeply"):
        _client(server).chat([user_message("hi")])


def test_list_form_content_parts_are_joined(raw_server: Callable[..., RawServer]) -> None:
    parts = [{"type": "text", "text": '{"a": '}, {"type": "text", "text": "1}"}]
    server = raw_server(_answer(_completion(parts)))
    assert _client(server).chat([user_message("hi")]).text == '{"a": 1}'


@pytest.mark.parametrize("body", [b'{"choices": ["x"]}', b'{"choices": [{"message": "x"}]}', b'{"choices": {}}',
                                  b'["not", "an", "object"]', b'{"choices": [{"message": {"tool_calls": [5]}}]}'],
                         ids=["choice-str", "message-str", "choices-dict", "top-list", "tool-calls-int"])
def test_malformed_shapes_are_a_model_error(raw_server: Callable[..., RawServer], body: bytes) -> None:
    server = raw_server(_answer(body))
    with pytest.raises(ModelError, match="not a chat completion"):
        _client(server).chat([user_message("hi")])


@pytest.mark.parametrize("usage", [{"prompt_tokens": "lots", "completion_tokens": None}, [1, 2],
                                   {"prompt_tokens": float("inf")}, {"prompt_tokens": -5, "total_tokens": True}])
def test_malformed_usage_is_read_as_zero(raw_server: Callable[..., RawServer], usage: Any) -> None:
    server = raw_server(_answer(_completion("ok", usage=usage).replace(b"Infinity", b"1e999")))
    out = _client(server).chat([user_message("hi")])
    assert out.text == "ok" and out.usage.prompt_tokens == 0 and out.usage.total_tokens >= 0


def test_a_huge_planner_answer_is_refused_before_it_is_parsed_or_kept(raw_server: Callable[..., RawServer]) -> None:
    from omniact_sdk.builtin import Speak
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.errors import PlannerError
    from omniact_sdk.planners.llm import LLMPlanner
    from omniact_sdk.skills import SkillRegistry
    from omniact_sdk.validation import MAX_RAW_CHARS

    answer = json.dumps({"current_step_analysis": {"task_progress": "y" * 2_000_000}, "next_step": None})
    server = raw_server(_answer(_completion(answer)))
    reg = SkillRegistry()
    reg.register(Speak())
    planner = LLMPlanner(_client(server), max_repairs=1, use_schema=False)
    with pytest.raises(PlannerError, match="limit"):
        planner.next_step(PlanningContext(request="hi", registry=reg))
    assert planner.last_answers and all(len(a) < MAX_RAW_CHARS for a in planner.last_answers)
    repair = json.loads(server.requests[-1].partition(b"\r\n\r\n")[2])
    assert len(json.dumps(repair)) < 2 * MAX_RAW_CHARS  # the 2 MB answer was not sent back to the model
