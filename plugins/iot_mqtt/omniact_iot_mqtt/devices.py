"""What the plugin knows about one discovered device: its topics, its
capabilities and how to read its state. Protocol-neutral; the parsers in
:mod:`.discovery` fill it from Home Assistant or Zigbee2MQTT announcements."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any, Optional

LIGHT = "light"
CLIMATE = "climate"
SELECT = "select"
AUDIO = "audio"
KINDS = (LIGHT, CLIMATE, SELECT, AUDIO)

_MISSING = object()
# The Jinja templates real devices use to pick a JSON field; others are not evaluated.
_TEMPLATE = re.compile(r"^\{\{\s*value_json(?:\.(\w+)|\[\s*['\"]([^'\"]+)['\"]\s*\])\s*\}\}$")


def template_key(template: Optional[str]) -> Optional[str]:
    """The JSON key a ``{{ value_json.key }}`` template reads; None for a raw payload.

    Raises ValueError for templates this plugin cannot evaluate.
    """
    if template is None or template.strip() in ("", "{{ value }}", "{{value}}"):
        return None
    m = _TEMPLATE.match(template.strip())
    if not m:
        raise ValueError(f"unsupported template {template!r} (only {{{{ value_json.KEY }}}} is understood)")
    return m.group(1) or m.group(2)


@dataclass(frozen=True)
class StateField:
    """One device attribute read from a state topic: whole JSON object
    (``json_object``), one JSON key, or the raw payload."""

    attribute: str  # our name: state, brightness, mode, temperature, fan_mode, option, ...
    key: Optional[str] = None  # JSON key; None: raw payload string
    json_object: bool = False  # payload is an object whose keys map 1:1 to attributes


@dataclass(frozen=True)
class Availability:
    topic: str
    payload_available: str = "online"
    payload_not_available: str = "offline"
    key: Optional[str] = None  # value_template's JSON key

    def parse(self, payload: bytes) -> Optional[bool]:
        text = payload.decode("utf-8", "replace").strip()
        value: Any = text
        if self.key is not None or text.startswith("{"):
            try:
                obj = json.loads(text)
            except ValueError:
                obj = None
            if isinstance(obj, dict):  # Zigbee2MQTT >= 1.30 sends {"state": "online"}
                value = obj.get(self.key or "state", text)
        if value == self.payload_available:
            return True
        if value == self.payload_not_available:
            return False
        return None


@dataclass
class DeviceSpec:
    """A device the planner can address by ``name`` (or any of ``aliases``)."""

    kind: str
    uid: str
    name: str
    protocol: str  # "homeassistant" | "zigbee2mqtt"
    command_topic: str
    aliases: tuple[str, ...] = ()
    state_fields: dict[str, tuple[StateField, ...]] = field(default_factory=dict)  # topic -> fields
    availability: tuple[Availability, ...] = ()
    availability_mode: str = "latest"  # all | any | latest (Home Assistant semantics)
    command_topics: dict[str, str] = field(default_factory=dict)  # attribute -> topic (climate)
    capabilities: dict[str, Any] = field(default_factory=dict)
    source_topic: str = ""  # the discovery topic or bridge topic it came from

    def labels(self) -> list[str]:
        return [self.name, *self.aliases]

    def read(self, topic: str, payload: bytes) -> dict[str, Any]:
        """The attributes a message on ``topic`` carries (may be empty)."""
        out: dict[str, Any] = {}
        text = payload.decode("utf-8", "replace")
        parsed: Any = _MISSING
        for f in self.state_fields.get(topic, ()):
            if f.json_object or f.key is not None:
                if parsed is _MISSING:
                    try:
                        parsed = json.loads(text)
                    except ValueError:
                        parsed = None
                if not isinstance(parsed, dict):
                    continue
                if f.json_object:
                    out.update(parsed)
                elif f.key in parsed:
                    out[f.attribute] = parsed[f.key]
            else:
                out[f.attribute] = text
        return out

    def describe(self) -> dict[str, Any]:
        """A JSON-able summary (for planners, ``data`` and docs)."""
        caps = {k: v for k, v in self.capabilities.items() if not k.startswith("_")}
        return {"name": self.name, "kind": self.kind, "protocol": self.protocol, "uid": self.uid, **caps}


def normalize_name(text: str) -> str:
    """Case- and separator-insensitive form: 'Living-Room_Light' -> 'living room light'."""
    return " ".join(re.sub(r"[\s_\-./']+", " ", text.lower()).split())
