"""A client for OpenAI-compatible ``/v1/chat/completions`` endpoints (vLLM,
SGLang, llama.cpp server, Ollama, hosted APIs), standard library only.

Transient failures (connection errors, timeouts, HTTP 429 and 5xx) are retried
with exponential backoff; token usage is recorded per call and in total.
Structured output is requested in the form the server honours
(``response_format``):

``json_schema``  ``{"type": "json_schema", "json_schema": {...}}`` (OpenAI, vLLM, SGLang)
``json_object_schema``  ``{"type": "json_object", "schema": {...}}`` (llama.cpp's server)
``json_object``  ``{"type": "json_object"}`` (JSON, no schema: Ollama and older servers)
``none``  nothing; rely on the prompt and validation
"""

from __future__ import annotations

import json
import os
import random
import socket
import threading
import time
import urllib.error
import urllib.request
from dataclasses import dataclass, field
from typing import Any, Iterable, Literal, Optional, Sequence

from .errors import ModelError, ModelTimeoutError, ModelUnavailableError
from .images import ImageLike, image_data_url

ResponseFormat = Literal["json_schema", "json_object_schema", "json_object", "none"]
_RESPONSE_FORMATS = ("json_schema", "json_object_schema", "json_object", "none")
_RETRY_STATUS = frozenset({408, 409, 425, 429, 500, 502, 503, 504})
_MAX_BODY_SHOWN = 300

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
        if not isinstance(data, dict):
            return cls()
        prompt = int(data.get("prompt_tokens") or 0)
        completion = int(data.get("completion_tokens") or 0)
        return cls(prompt, completion, int(data.get("total_tokens") or prompt + completion))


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
    local servers need none. ``timeout`` bounds each attempt (connect and each
    read), ``max_retries`` counts attempts after the first.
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
    ) -> None:
        if response_format not in _RESPONSE_FORMATS:
            raise ValueError(f"response_format must be one of {', '.join(_RESPONSE_FORMATS)}, "
                             f"not {response_format!r}")
        if timeout <= 0:
            raise ValueError("timeout must be positive (seconds)")
        if max_retries < 0:
            raise ValueError("max_retries must be >= 0")
        self.url = _completions_url(base_url)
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
        last: Optional[ModelError] = None
        for attempt in range(1, self.max_retries + 2):
            try:
                completion = self._post(data, stream=stream)
            except _Transient as exc:
                last = exc.error
                if attempt > self.max_retries:
                    break
                time.sleep(self._delay(attempt, exc.retry_after))
                continue
            completion.latency_s = time.monotonic() - started
            completion.attempts = attempt
            with self._lock:
                self.usage.add(completion.usage)
                self.calls += 1
            return completion
        assert last is not None
        tries = self.max_retries + 1
        detail = f"{last} (after {tries} attempt{'s' if tries > 1 else ''})"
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

    def _post(self, data: bytes, *, stream: bool) -> ChatCompletion:
        headers = {"Content-Type": "application/json", "Accept": "application/json", **self.headers}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        request = urllib.request.Request(self.url, data=data, headers=headers, method="POST")
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                if stream:
                    return _read_stream(response)
                payload = response.read()
        except urllib.error.HTTPError as exc:
            text = _body_text(exc)
            message = f"{self.url} answered HTTP {exc.code}: {text[:_MAX_BODY_SHOWN]}"
            if exc.code in _RETRY_STATUS:
                raise _Transient(ModelUnavailableError(message, status=exc.code, body=text),
                                 _retry_after(exc.headers.get("Retry-After"))) from None
            raise ModelError(message, status=exc.code, body=text) from None
        except (socket.timeout, TimeoutError) as exc:
            raise _Transient(ModelTimeoutError(f"no answer from {self.url} within {self.timeout:g} s")) from exc
        except urllib.error.URLError as exc:
            if isinstance(exc.reason, (socket.timeout, TimeoutError)):
                raise _Transient(ModelTimeoutError(f"no answer from {self.url} within {self.timeout:g} s")) from exc
            raise _Transient(ModelUnavailableError(f"cannot reach {self.url}: {exc.reason}")) from exc
        except (ConnectionError, OSError) as exc:  # reset mid-response, refused
            raise _Transient(ModelUnavailableError(f"connection to {self.url} failed: {exc}")) from exc
        return _parse_completion(payload, self.url)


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


def _body_text(exc: urllib.error.HTTPError) -> str:
    try:
        return exc.read().decode("utf-8", "replace")
    except Exception:
        return ""


def _parse_completion(payload: bytes, url: str) -> ChatCompletion:
    try:
        data = json.loads(payload)
        choice = data["choices"][0]
        message = choice.get("message") or {}
        text = message.get("content")
        if text is None and message.get("tool_calls"):
            text = message["tool_calls"][0]["function"]["arguments"]
    except (ValueError, KeyError, IndexError, TypeError) as exc:
        shown = payload[:_MAX_BODY_SHOWN].decode("utf-8", "replace")
        raise ModelError(f"{url} answered something that is not a chat completion ({exc}): {shown}") from None
    return ChatCompletion(text=text or "", model=str(data.get("model", "")),
                          finish_reason=str(choice.get("finish_reason") or ""),
                          usage=Usage.from_json(data.get("usage")), raw=data)


def _read_stream(response: Any) -> ChatCompletion:
    """Accumulate a server-sent-events stream of completion chunks."""
    parts: list[str] = []
    usage = Usage()
    finish = ""
    model = ""
    for line in _lines(response):
        if not line.startswith("data:"):
            continue
        chunk = line[5:].strip()
        if chunk == "[DONE]":
            break
        try:
            data = json.loads(chunk)
        except ValueError:
            continue
        model = data.get("model", model)
        if data.get("usage"):
            usage = Usage.from_json(data["usage"])
        for choice in data.get("choices") or []:
            delta = choice.get("delta") or {}
            if delta.get("content"):
                parts.append(delta["content"])
            if choice.get("finish_reason"):
                finish = choice["finish_reason"]
    return ChatCompletion(text="".join(parts), model=model, finish_reason=finish, usage=usage)


def _lines(response: Any) -> Iterable[str]:
    for raw in response:
        yield raw.decode("utf-8", "replace").rstrip("\r\n")
