"""``send_notification(message, topic)``: publish a push notification to an
ntfy server (``POST /<topic>``), or to an in-memory outbox offline.

Publishing is not idempotent, so it is never retried.
"""

from __future__ import annotations

import hashlib
import itertools
import threading
from collections import deque
from datetime import datetime, timezone
from typing import Any, Callable, Optional

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..settings import ToolSettings, UrlStr

TOPIC = r"^[A-Za-z0-9_-]{1,64}$"


class Params(SkillParams):
    message: str = Field(min_length=1, max_length=4000, description="The notification text.")
    topic: Optional[str] = Field(default=None, pattern=TOPIC,
                                 description="Notification topic (channel); empty: the configured default.")


class Result(ResultModel):
    id: str
    topic: str
    time: str
    message: str
    channel: str  # "ntfy" or "outbox"


class Settings(ToolSettings):
    base_url: Optional[UrlStr] = "https://ntfy.sh"
    default_topic: Optional[str] = Field(default=None, pattern=TOPIC)
    title: Optional[str] = Field(default="OmniAct", max_length=200)
    priority: int = Field(default=3, ge=1, le=5)
    tags: Optional[str] = Field(default="robot", max_length=200, description="comma-separated ntfy tags")


class _Published(WireModel):
    id: str
    time: int
    topic: str
    event: str = "message"


def _topic(params: Params, env: ToolEnv, fallback: Optional[str] = None) -> str:
    s: Settings = env.settings  # type: ignore[assignment]
    topic = params.topic or s.default_topic or fallback
    if not topic:
        raise SkillFailure(ResultCode.INVALID, "no topic given and settings.web_tools.send_notification.default_topic "
                        "is not set", reason="no_topic")
    return topic


class Outbox:
    """The offline provider's sent messages (the newest 100), for demos and tests."""

    def __init__(self) -> None:
        self.sent: deque[dict[str, Any]] = deque(maxlen=100)
        self._count = itertools.count()
        self._lock = threading.Lock()

    def add(self, topic: str, message: str, when: str) -> dict[str, Any]:
        with self._lock:
            n = next(self._count)
            digest = hashlib.sha256(f"{n}|{topic}|{message}".encode()).hexdigest()[:12]
            entry = {"id": digest, "topic": topic, "time": when, "message": message, "channel": "outbox"}
            self.sent.append(entry)
            return entry


class SendNotification(WebTool):
    """Send a push notification to the user's phone (a short message on a topic)."""

    name = "send_notification"
    Params = Params
    Result = Result
    Settings = Settings
    service = "ntfy"
    examples = (
        'send a notification to my phone saying <dinner is ready>',
        'notify me that <the laundry is done>',
        'ping my phone: <call mom>',
        'push a message to my phone that <the door is open>',
        'alert me that <the oven is on>',
        'text my phone a reminder to <buy milk>',
    )
    sentences = (
        "(notify|alert) me [that] {message}",
        "send [me] a (notification|push message|alert) [saying|that] {message}",
        "send [a] (notification|push message) to {topic} [saying|that] {message}",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        topic = _topic(params, env)
        # ntfy reads metadata from headers; header values must be latin-1, so non-ASCII titles are dropped.
        headers = {"Priority": str(s.priority), "Content-Type": "text/plain; charset=utf-8"}
        if s.title and s.title.isascii():
            headers["Title"] = s.title
        if s.tags and s.tags.isascii():
            headers["Tags"] = s.tags
        key = env.api_key()
        if key:
            headers["Authorization"] = f"Bearer {key}"
        resp = env.http().request("POST", f"{env.url()}/{topic}", headers=headers, body=params.message.encode("utf-8"))
        pub = parse_wire(_Published, resp.json(), "ntfy")
        when = datetime.fromtimestamp(pub.time, tz=timezone.utc).isoformat()
        return Result(id=pub.id, topic=pub.topic, time=when, message=params.message, channel="ntfy")

    def offline(self, params: Params, env: ToolEnv) -> Result:
        topic = _topic(params, env, fallback="omniact")
        outbox: Outbox = env.resource("outbox", Outbox)
        entry = outbox.add(topic, params.message, env.now().isoformat(timespec="seconds"))
        env.ctx.logger.info("notification to %s (offline outbox): %s", topic, params.message)
        return Result(**entry)

    def result_message(self, result: Result) -> str:
        if result.channel == "ntfy":
            return f"I sent the notification to {result.topic}."
        return f"The notification is saved in the offline outbox for {result.topic}; nothing was sent."


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(SendNotification())
