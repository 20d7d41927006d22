"""The OpenAI-compatible client against a real HTTP server process on loopback."""

from __future__ import annotations

import base64
import socket
from typing import Any

import numpy as np
import pytest

from omniact_sdk.models import (
    ModelError,
    ModelTimeoutError,
    ModelUnavailableError,
    OpenAIChatClient,
    encode_png,
    user_message,
)


def _client(server: Any, **kw: Any) -> OpenAIChatClient:
    kw.setdefault("backoff", 0.01)
    return OpenAIChatClient(server.url + "/v1", model="canned", **kw)


def test_answer_usage_and_request_body(server: Any) -> None:
    server.script({"content": "hello", "usage": {"prompt_tokens": 11, "completion_tokens": 2, "total_tokens": 13}})
    client = _client(server, api_key="sk-test", response_format="json_object_schema")
    out = client.chat([user_message("hi")], schema={"type": "object"})
    assert out.text == "hello" and out.finish_reason == "stop"
    assert (out.usage.prompt_tokens, out.usage.completion_tokens, out.usage.total_tokens) == (11, 2, 13)
    assert client.usage.total_tokens == 13 and client.calls == 1
    [req] = server.requests()
    assert req["body"]["response_format"] == {"type": "json_object", "schema": {"type": "object"}}
    assert req["body"]["model"] == "canned" and req["body"]["temperature"] == 0.0
    assert req["headers"]["Authorization"] == "Bearer sk-test"


@pytest.mark.parametrize("form,expected", [
    ("json_schema", {"type": "json_schema", "json_schema": {"name": "answer", "schema": {"type": "object"},
                                                            "strict": False}}),
    ("json_object", {"type": "json_object"}),
    ("none", None),
])
def test_response_format_forms(form: str, expected: Any) -> None:
    client = OpenAIChatClient("http://127.0.0.1:1", response_format=form)  # type: ignore[arg-type]
    body = client.build_body([user_message("x")], schema={"type": "object"})
    assert body.get("response_format") == expected


def test_bad_response_format_is_refused() -> None:
    with pytest.raises(ValueError, match="response_format must be one of"):
        OpenAIChatClient(response_format="grammar")  # type: ignore[arg-type]


def test_retries_transient_errors_then_succeeds(server: Any) -> None:
    server.script({"status": 503, "content": "loading model"}, {"status": 429, "content": "slow down",
                                                                 "headers": {"Retry-After": "0"}},
                  {"content": "ok"})
    out = _client(server, max_retries=2).chat([user_message("hi")])
    assert out.text == "ok" and out.attempts == 3
    assert len(server.requests()) == 3


def test_client_errors_are_not_retried(server: Any) -> None:
    server.script({"status": 400, "content": "bad request: unknown field"}, {"content": "never sent"})
    with pytest.raises(ModelError, match="HTTP 400: .*unknown field") as info:
        _client(server, max_retries=3).chat([user_message("hi")])
    assert info.value.status == 400
    assert len(server.requests()) == 1


def test_gives_up_after_retries_with_a_clear_error(server: Any) -> None:
    server.script(default={"status": 502, "content": "bad gateway"})
    with pytest.raises(ModelUnavailableError, match="after 2 attempts.*model server is running"):
        _client(server, max_retries=1).chat([user_message("hi")])


def test_timeout(server: Any) -> None:
    server.script({"content": "late", "delay": 1.0}, {"content": "late", "delay": 1.0})
    with pytest.raises(ModelTimeoutError, match="within 0.3 s.*raise the client's timeout") as info:
        _client(server, timeout=0.3, max_retries=1).chat([user_message("hi")])
    assert isinstance(info.value, TimeoutError)


def test_nothing_listening_is_unavailable() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nothing listens there
    client = OpenAIChatClient(f"http://127.0.0.1:{port}", max_retries=1, backoff=0.01)
    with pytest.raises(ModelUnavailableError, match="cannot reach"):
        client.chat([user_message("hi")])


def test_streaming_accumulates_text_and_usage(server: Any) -> None:
    server.script({"content": '{"next_step": null, "long": "enough to need several chunks"}',
                   "usage": {"prompt_tokens": 5, "completion_tokens": 9, "total_tokens": 14}})
    out = _client(server).chat([user_message("hi")], stream=True)
    assert out.text == '{"next_step": null, "long": "enough to need several chunks"}'
    assert out.usage.total_tokens == 14 and out.finish_reason == "stop"
    assert server.requests()[0]["body"]["stream"] is True


def test_images_travel_as_png_data_urls(server: Any) -> None:
    server.script({"content": "seen"})
    image = np.zeros((6, 8, 3), dtype=np.uint8)
    image[2:4, 2:6] = (255, 0, 0)
    _client(server).chat([user_message("what is this?", [image])])
    content = server.requests()[0]["body"]["messages"][0]["content"]
    assert content[0] == {"type": "text", "text": "what is this?"}
    url = content[1]["image_url"]["url"]
    assert url.startswith("data:image/png;base64,")
    assert base64.b64decode(url.split(",", 1)[1]) == encode_png(image)


def test_png_encoder_output_decodes_to_the_same_pixels() -> None:
    import zlib

    image = (np.arange(5 * 7 * 3) % 251).astype(np.uint8).reshape(5, 7, 3)
    png = encode_png(image)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    idat = png[png.index(b"IDAT") + 4: png.index(b"IEND") - 8]
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(5, 1 + 7 * 3)
    assert (raw[:, 0] == 0).all() and (raw[:, 1:].reshape(5, 7, 3) == image).all()


def test_base_url_forms() -> None:
    for base in ("http://h:1", "http://h:1/", "http://h:1/v1", "http://h:1/v1/chat/completions"):
        assert OpenAIChatClient(base).url == "http://h:1/v1/chat/completions"
