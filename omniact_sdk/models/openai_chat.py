"""A client for OpenAI-compatible ``/v1/chat/completions`` endpoints (vLLM,
SGLang, llama.cpp server, Ollama, hosted APIs), standard library only.

Transient failures (connection errors, timeouts, HTTP 429 and 5xx) are retried
with exponential backoff; token usage is recorded per call and in total.
``timeout`` is a wall-clock deadline over each attempt's whole exchange
(connect, request, status line, headers, body), not a per-read limit, and
``deadline`` bounds all attempts together; an answer larger than
``max_response_bytes`` is refused unread. An answer of an unexpected shape is
repaired where the meaning is plain (content given as a list of text parts,
token counts that are not numbers) and is otherwise a :class:`ModelError` that
says what was wrong, never a ``RecursionError`` or ``AttributeError``.
Structured output is requested in the form the server honours
(``response_format``):

``json_schema``  ``{"type": "json_schema", "json_schema": {...}}`` (OpenAI, vLLM, SGLang)
``json_object_schema``  ``{"type": "json_object", "schema": {...}}`` (llama.cpp's server)
``json_object``  ``{"type": "json_object"}`` (JSON, no schema: Ollama and older servers)
``none``  nothing; rely on the prompt and validation
"""

from __future__ import annotations

import http.client
import json
import os
import random
import socket
import ssl
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Iterable, Literal, Optional, Sequence
from urllib.parse import urlsplit

from ..deadline import SocketDeadline
from .errors import ModelError, ModelTimeoutError, ModelUnavailableError
from .images import ImageLike, image_data_url

ResponseFormat = Literal["json_schema", "json_object_schema", "json_object", "none"]
_RESPONSE_FORMATS = ("json_schema", "json_object_schema", "json_object", "none")
_RETRY_STATUS = frozenset({408, 409, 425, 429, 500, 502, 503, 504})
_MAX_BODY_SHOWN = 300
_CHUNK = 64 * 1024

Message = dict[str, Any]


def system_message(text: str) -> Message:
    return {"role": "system", "content": text}


def assistant_message(text: str) -> Message:
    return {"role": "assistant", "content": text}


def user_message(text: str, images: Sequence[ImageLike] = (), *, image_format: str = "png",
                 detail: Optional[str] = None) -> Message:
    """A user turn with text and, optionally, images as base64 data URLs."""
    if not images:
        return {"role": "user", "content": text}
    parts: list[dict[str, Any]] = [{"type": "text", "text": text}]
    for image in images:
        url: dict[str, Any] = {"url": image_data_url(image, image_format=image_format)}
        if detail:
            url["detail"] = detail
        parts.append({"type": "image_url", "image_url": url})
    return {"role": "user", "content": parts}


@dataclass
class Usage:
    prompt_tokens: int = 0
    completion_tokens: int = 0
    total_tokens: int = 0

    def add(self, other: "Usage") -> None:
        self.prompt_tokens += other.prompt_tokens
        self.completion_tokens += other.completion_tokens
        self.total_tokens += other.total_tokens

    @classmethod
    def from_json(cls, data: Any) -> "Usage":
        """Token counts; a missing or malformed count (not a whole number >= 0) reads as 0."""
        if not isinstance(data, dict):
            return cls()
        prompt = _count(data.get("prompt_tokens"))
        completion = _count(data.get("completion_tokens"))
        return cls(prompt, completion, _count(data.get("total_tokens")) or prompt + completion)


def _count(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < (1 << 53):
        return 0  # NaN and infinity fail the range test too
    return int(value)


@dataclass
class ChatCompletion:
    """One answer: its text, why it stopped, token usage and how long it took."""

    text: str
    model: str = ""
    finish_reason: str = ""
    usage: Usage = field(default_factory=Usage)
    latency_s: float = 0.0
    attempts: int = 1
    raw: dict[str, Any] = field(default_factory=dict, repr=False)


class OpenAIChatClient:
    """Chat completions over HTTP. Thread-safe; one instance per endpoint.

    ``api_key`` falls back to the environment variable named by ``api_key_env``;
    local servers need none. ``timeout`` is the wall-clock limit of each
    attempt, whole exchange included; ``deadline`` (default: every attempt's
    timeout plus the backoff between them) bounds one :meth:`chat` call;
    ``max_retries`` counts attempts after the first; ``max_response_bytes``
    caps an answer's size.
    """

    def __init__(
        self,
        base_url: str = "http://127.0.0.1:8080/v1",
        model: str = "default",
        *,
        api_key: Optional[str] = None,
        api_key_env: str = "OPENAI_API_KEY",
        timeout: float = 60.0,
        max_retries: int = 2,
        backoff: float = 0.5,
        backoff_max: float = 8.0,
        response_format: ResponseFormat = "json_schema",
        temperature: float = 0.0,
        max_tokens: Optional[int] = 1024,
        headers: Optional[dict[str, str]] = None,
        extra_body: Optional[dict[str, Any]] = None,
        deadline: Optional[float] = None,
        max_response_bytes: int = 8 * 1024 * 1024,
        ssl_context: Optional[ssl.SSLContext] = None,
    ) -> None:
        if response_format not in _RESPONSE_FORMATS:
            raise ValueError(f"response_format must be one of {', '.join(_RESPONSE_FORMATS)}, "
                             f"not {response_format!r}")
        if timeout <= 0:
            raise ValueError("timeout must be positive (seconds)")
        if max_retries < 0:
            raise ValueError("max_retries must be >= 0")
        if deadline is not None and deadline <= 0:
            raise ValueError("deadline must be positive (seconds)")
        if max_response_bytes < 1024:
            raise ValueError("max_response_bytes must be at least 1024")
        self.url = _completions_url(base_url)
        parts = urlsplit(self.url)
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(f"base_url must be an http:// or https:// URL, not {base_url!r}")
        self.model = model
        self.api_key = api_key if api_key is not None else os.environ.get(api_key_env) or None
        self.timeout = float(timeout)
        self.max_retries = int(max_retries)
        self.backoff = float(backoff)
        self.backoff_max = float(backoff_max)
        self.response_format = response_format
        self.temperature = temperature
        self.max_tokens = max_tokens
        self.headers = dict(headers or {})
        self.extra_body = dict(extra_body or {})
        self.deadline = float(deadline) if deadline is not None else None
        self.max_response_bytes = int(max_response_bytes)
        self.ssl_context = ssl_context
        self.usage = Usage()
        self.calls = 0
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"OpenAIChatClient({self.url!r}, model={self.model!r})"

    # -- request body ------------------------------------------------------
    def response_format_body(self, schema: dict[str, Any], name: str = "answer") -> Optional[dict[str, Any]]:
        """The ``response_format`` value this client sends for ``schema``."""
        if self.response_format == "json_schema":
            return {"type": "json_schema", "json_schema": {"name": name, "schema": schema, "strict": False}}
        if self.response_format == "json_object_schema":
            return {"type": "json_object", "schema": schema}
        if self.response_format == "json_object":
            return {"type": "json_object"}
        return None

    def build_body(self, messages: Sequence[Message], *, schema: Optional[dict[str, Any]] = None,
                   schema_name: str = "answer", temperature: Optional[float] = None,
                   max_tokens: Optional[int] = None, stream: bool = False) -> dict[str, Any]:
        body: dict[str, Any] = {
            "model": self.model,
            "messages": list(messages),
            "temperature": self.temperature if temperature is None else temperature,
        }
        limit = self.max_tokens if max_tokens is None else max_tokens
        if limit:
            body["max_tokens"] = limit
        if schema is not None:
            fmt = self.response_format_body(schema, schema_name)
            if fmt is not None:
                body["response_format"] = fmt
        if stream:
            body["stream"] = True
            body["stream_options"] = {"include_usage": True}
        body.update(self.extra_body)
        return body

    # -- calls -------------------------------------------------------------
    def chat(self, messages: Sequence[Message], *, schema: Optional[dict[str, Any]] = None,
             schema_name: str = "answer", temperature: Optional[float] = None,
             max_tokens: Optional[int] = None, stream: bool = False) -> ChatCompletion:
        """Send ``messages`` and return the first choice's text.

        Raises :class:`ModelTimeoutError` or :class:`ModelUnavailableError` when
        every attempt failed transiently, :class:`ModelError` otherwise.
        """
        body = self.build_body(messages, schema=schema, schema_name=schema_name,
                               temperature=temperature, max_tokens=max_tokens, stream=stream)
        data = json.dumps(body).encode("utf-8")
        started = time.monotonic()
        ends = started + (self.deadline if self.deadline is not None
                          else (self.timeout + self.backoff_max) * (self.max_retries + 1))
        last: Optional[ModelError] = None
        tries = 0
        for attempt in range(1, self.max_retries + 2):
            left = ends - time.monotonic()
            if left <= 0:
                break
            tries = attempt
            try:
                completion = self._post(data, stream=stream, until=time.monotonic() + min(self.timeout, left))
            except _Transient as exc:
                last = exc.error
                pause = self._delay(attempt, exc.retry_after)
                if attempt > self.max_retries or time.monotonic() + pause >= ends:
                    break
                time.sleep(pause)
                continue
            completion.latency_s = time.monotonic() - started
            completion.attempts = attempt
            with self._lock:
                self.usage.add(completion.usage)
                self.calls += 1
            return completion
        if last is None:
            last = ModelTimeoutError(f"no answer from {self.url} within the deadline")
        detail = f"{last} (after {tries} attempt{'s' if tries != 1 else ''}, {time.monotonic() - started:.1f} s)"
        if isinstance(last, ModelTimeoutError):
            raise ModelTimeoutError(f"{detail}; check that the server is up and not overloaded, "
                                    f"or raise the client's timeout ({self.timeout:g} s)",
                                    status=last.status, body=last.body)
        raise ModelUnavailableError(f"{detail}; check base_url and that the model server is running",
                                    status=last.status, body=last.body)

    def _delay(self, attempt: int, retry_after: Optional[float]) -> float:
        if retry_after is not None:
            return min(retry_after, self.backoff_max)
        base = min(self.backoff * (2 ** (attempt - 1)), self.backoff_max)
        return base * (0.5 + random.random() / 2)  # jitter so clients do not retry in lockstep

    def _connection(self, timeout: float) -> http.client.HTTPConnection:
        parts = urlsplit(self.url)
        host, port = parts.hostname or "", parts.port
        if parts.scheme == "https":
            return http.client.HTTPSConnection(host, port, timeout=timeout,
                                               context=self.ssl_context or ssl.create_default_context())
        return http.client.HTTPConnection(host, port, timeout=timeout)

    def _post(self, data: bytes, *, stream: bool, until: float) -> ChatCompletion:
        """One attempt, all of it (connect to the last byte) before ``until`` (monotonic)."""
        headers = {"Content-Type": "application/json", "Accept": "application/json",
                   "Accept-Encoding": "identity", **self.headers}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        parts = urlsplit(self.url)
        target = parts.path + (f"?{parts.query}" if parts.query else "")
        limit = max(0.001, until - time.monotonic())
        timed_out = _Transient(ModelTimeoutError(f"no answer from {self.url} within {self.timeout:g} s"))
        conn = self._connection(limit)
        try:
            try:
                conn.connect()
            except (socket.timeout, TimeoutError):
                raise timed_out from None
            except ssl.SSLError as exc:
                raise ModelUnavailableError(f"TLS with {self.url} failed: {exc}") from None
            except OSError as exc:
                raise _Transient(ModelUnavailableError(f"cannot reach {self.url}: {exc}")) from exc
            assert conn.sock is not None
            guard = SocketDeadline(conn.sock, until)
            try:
                with guard:
                    conn.request("POST", target, body=data, headers=headers)
                    response = conn.getresponse()
                    if response.status >= 400:
                        text = self._read_body(response).decode("utf-8", "replace")
                        message = f"{self.url} answered HTTP {response.status}: {text[:_MAX_BODY_SHOWN]}"
                        if response.status in _RETRY_STATUS:
                            raise _Transient(ModelUnavailableError(message, status=response.status, body=text),
                                             _retry_after(response.getheader("Retry-After")))
                        raise ModelError(message, status=response.status, body=text)
                    if stream:
                        completion = _read_stream(response, self.max_response_bytes, self.url)
                    else:
                        payload = self._read_body(response)
                if guard.fired:
                    raise timed_out
            except (socket.timeout, TimeoutError):
                raise timed_out from None
            except (http.client.HTTPException, OSError) as exc:  # reset mid-response, refused, cut by the deadline
                if guard.fired:
                    raise timed_out from None
                raise _Transient(ModelUnavailableError(f"connection to {self.url} failed: "
                                                       f"{type(exc).__name__}: {exc}")) from exc
        finally:
            conn.close()
        if stream:
            return completion
        return _parse_completion(payload, self.url)

    def _read_body(self, response: http.client.HTTPResponse) -> bytes:
        length = response.getheader("Content-Length")
        if length and length.isdigit() and int(length) > self.max_response_bytes:
            raise ModelError(_too_large(self.url, self.max_response_bytes))
        chunks, size = [], 0
        while True:
            chunk = response.read1(_CHUNK)
            if not chunk:
                return b"".join(chunks)
            size += len(chunk)
            if size > self.max_response_bytes:
                raise ModelError(_too_large(self.url, self.max_response_bytes))
            chunks.append(chunk)


def _too_large(url: str, limit: int) -> str:
    return (f"{url} sent an answer larger than {limit} bytes; it was refused unread "
            "(raise max_response_bytes if that is expected)")


class _Transient(Exception):
    def __init__(self, error: ModelError, retry_after: Optional[float] = None) -> None:
        super().__init__(str(error))
        self.error = error
        self.retry_after = retry_after


def _completions_url(base_url: str) -> str:
    url = base_url.rstrip("/")
    if url.endswith("/chat/completions"):
        return url
    if not url.endswith("/v1"):
        url += "/v1"
    return url + "/chat/completions"


def _retry_after(value: Optional[str]) -> Optional[float]:
    try:
        return max(0.0, float(value)) if value else None
    except ValueError:
        return None


def _parse_completion(payload: bytes, url: str) -> ChatCompletion:
    shown = payload[:_MAX_BODY_SHOWN].decode("utf-8", "replace")

    def bad(why: str) -> ModelError:
        return ModelError(f"{url} answered something that is not a chat completion ({why}): {shown}")

    try:
        data = json.loads(payload)
    except RecursionError:
        raise bad("the JSON is nested too deeply") from None
    except ValueError as exc:
        raise bad(f"not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise bad(f"a JSON {type(data).__name__}, not an object")
    choices = data.get("choices")
    if not isinstance(choices, list) or not choices:
        raise bad("no 'choices' list")
    choice = choices[0]
    if not isinstance(choice, dict):
        raise bad(f"choices[0] is a {type(choice).__name__}, not an object")
    message = choice.get("message")
    if message is None:
        message = {}
    if not isinstance(message, dict):
        raise bad(f"choices[0].message is a {type(message).__name__}, not an object")
    text = _content_text(message.get("content"))
    if text is None:
        calls = message.get("tool_calls")
        if calls:
            try:
                text = calls[0]["function"]["arguments"]
            except (KeyError, IndexError, TypeError):
                raise bad("choices[0].message.tool_calls[0] has no function arguments") from None
            if not isinstance(text, str):
                raise bad("the tool call's arguments are not a string")
    return ChatCompletion(text=text or "", model=str(data.get("model") or "")[:200],
                          finish_reason=str(choice.get("finish_reason") or "")[:64],
                          usage=Usage.from_json(data.get("usage")), raw=data)


def _content_text(content: Any) -> Optional[str]:
    """A message's text: a string, or the text parts of an OpenAI content-parts list joined."""
    if content is None or isinstance(content, str):
        return content
    if isinstance(content, list):
        texts = [p.get("text") for p in content if isinstance(p, dict) and p.get("type") in ("text", "output_text")]
        return "".join(t for t in texts if isinstance(t, str))
    return str(content) if isinstance(content, (int, float)) else None


def _read_stream(response: Any, max_bytes: int, url: str) -> ChatCompletion:
    """Accumulate a server-sent-events stream of completion chunks (at most ``max_bytes`` read)."""
    parts: list[str] = []
    usage = Usage()
    finish = ""
    model = ""
    for line in _lines(response, max_bytes, url):
        if not line.startswith("data:"):
            continue
        chunk = line[5:].strip()
        if chunk == "[DONE]":
            break
        try:
            data = json.loads(chunk)
        except (ValueError, RecursionError):
            continue
        if not isinstance(data, dict):
            continue
        model = str(data.get("model") or model)
        if data.get("usage"):
            usage = Usage.from_json(data["usage"])
        for choice in data.get("choices") if isinstance(data.get("choices"), list) else []:
            if not isinstance(choice, dict):
                continue
            delta = choice.get("delta") if isinstance(choice.get("delta"), dict) else {}
            text = _content_text(delta.get("content"))
            if text:
                parts.append(text)
            if choice.get("finish_reason"):
                finish = str(choice["finish_reason"])
    return ChatCompletion(text="".join(parts), model=model, finish_reason=finish, usage=usage)


def _lines(response: Any, max_bytes: int, url: str) -> Iterable[str]:
    size = 0
    while True:
        raw = response.readline(max_bytes + 1)
        if not raw:
            return
        size += len(raw)
        if size > max_bytes:
            raise ModelError(_too_large(url, max_bytes))
        yield raw.decode("utf-8", "replace").rstrip("\r\n")
