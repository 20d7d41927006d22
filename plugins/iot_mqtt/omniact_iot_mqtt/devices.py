"""What the plugin knows about one discovered device: its topics, its
capabilities and how to read its state. Protocol-neutral; the parsers in
:mod:`.discovery` (Home Assistant, Zigbee2MQTT) and :mod:`.tasmota` fill it."""

from __future__ import annotations

import json
import logging
import re
from dataclasses import dataclass, field
from typing import Any, Optional

from .templates import Template, TemplateError

log = logging.getLogger("omniact.iot_mqtt.devices")

LIGHT = "light"
SWITCH = "switch"
CLIMATE = "climate"
SELECT = "select"
AUDIO = "audio"
KINDS = (LIGHT, SWITCH, CLIMATE, SELECT, AUDIO)

Pairs = tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class StateField:
    """One device attribute read from a state topic: the whole JSON object
    (``json_object``, keys renamed by ``rename`` when given), one JSON ``key``,
    a Home Assistant ``template``, or the raw payload. ``values`` maps the
    device's words to ours (``payload_on`` -> ``ON``); a payload that is not
    in it is ignored, as Home Assistant ignores it."""

    attribute: str  # our name: state, brightness, mode, temperature, fan_mode, option, ...
    key: Optional[str] = None  # JSON key; None: raw payload string
    json_object: bool = False  # payload is an object whose keys map to attributes
    template: Optional[Template] = None
    values: Pairs = ()
    rename: Pairs = ()  # json_object: device key -> attribute (state_l1 -> state); empty: 1:1

    def read(self, text: str, parsed: Any, out: dict[str, Any]) -> None:
        if self.json_object:
            if isinstance(parsed, dict):
                if self.rename:
                    out.update({attr: parsed[k] for k, attr in self.rename if k in parsed})
                else:
                    out.update(parsed)
            return
        value: Any
        if self.template is not None:
            try:
                value = self.template.render_value(text)
            except TemplateError as exc:
                log.debug("%s", exc)
                return
            if value is None:
                return
        elif self.key is not None:
            if not isinstance(parsed, dict) or self.key not in parsed:
                return
            value = parsed[self.key]
        else:
            value = text
        if self.values:
            value = dict(self.values).get(str(value))
            if value is None:
                return
        out[self.attribute] = value


@dataclass(frozen=True)
class Availability:
    topic: str
    payload_available: str = "online"
    payload_not_available: str = "offline"
    template: Optional[Template] = None  # Home Assistant's value_template / availability_template

    def parse(self, payload: bytes) -> Optional[bool]:
        text = payload.decode("utf-8", "replace").strip()
        value: Any = text
        if self.template is not None:
            try:
                value = self.template.render_value(text)
            except TemplateError:
                return None
        elif text.startswith("{"):
            try:
                obj = json.loads(text)
            except ValueError:
                obj = None
            if isinstance(obj, dict):  # Zigbee2MQTT >= 1.30 sends {"state": "online"}
                value = obj.get("state", text)
        if value == self.payload_available:
            return True
        if value == self.payload_not_available:
            return False
        return None


@dataclass
class DeviceSpec:
    """A device the planner can address by ``name`` (or any of ``aliases``).

    ``schema`` says how commands are encoded (see :mod:`.commands`): ``json``
    (Home Assistant's JSON schema, Zigbee2MQTT), ``default`` and ``template``
    (Home Assistant's other light schemas; ``default`` also its switch),
    ``tasmota``, or ``topics`` (a raw payload per attribute topic: climate,
    select, media player)."""

    kind: str
    uid: str
    name: str
    protocol: str  # "homeassistant" | "zigbee2mqtt" | "tasmota"
    command_topic: str
    aliases: tuple[str, ...] = ()
    state_fields: dict[str, tuple[StateField, ...]] = field(default_factory=dict)  # topic -> fields
    availability: tuple[Availability, ...] = ()
    availability_mode: str = "latest"  # all | any | latest (Home Assistant semantics)
    # False: a device that never reported availability counts as online (Zigbee2MQTT's
    # availability feature is off by default); an "offline" report still counts.
    availability_required: bool = True
    command_topics: dict[str, str] = field(default_factory=dict)  # attribute -> topic
    command_templates: dict[str, Template] = field(default_factory=dict)  # attribute -> template
    capabilities: dict[str, Any] = field(default_factory=dict)
    source_topic: str = ""  # the discovery topic or bridge topic it came from
    schema: str = "topics"
    get_request: Optional[tuple[str, str]] = None  # (topic, payload) that makes the device report its state
    # Topics whose messages answer a command (Tasmota's stat/ responses); None: every state topic.
    # Other state topics (telemetry) still update the state but cannot confirm a command.
    confirm_topics: Optional[frozenset[str]] = None

    def labels(self) -> list[str]:
        return [self.name, *self.aliases]

    def all_labels(self) -> list[str]:
        """The labels plus the unique id, so that a device whose name clashes stays addressable."""
        return [*self.labels(), self.uid]

    def confirms(self, topic: str) -> bool:
        return self.confirm_topics is None or topic in self.confirm_topics

    def publish_topics(self) -> list[str]:
        """Every topic a command to this device is published on."""
        return [t for t in (self.command_topic, *self.command_topics.values(),
                            *([self.get_request[0]] if self.get_request else [])) if t]

    def subscribe_topics(self) -> list[str]:
        return [*self.state_fields, *(a.topic for a in self.availability)]

    def read(self, topic: str, payload: bytes) -> dict[str, Any]:
        """The attributes a message on ``topic`` carries (may be empty)."""
        out: dict[str, Any] = {}
        text = payload.decode("utf-8", "replace")
        try:
            parsed: Any = json.loads(text)
        except ValueError:
            parsed = None
        for f in self.state_fields.get(topic, ()):
            f.read(text, parsed, out)
        return out

    def describe(self) -> dict[str, Any]:
        """A JSON-able summary (for planners, ``data`` and docs)."""
        caps = {k: v for k, v in self.capabilities.items() if not k.startswith("_")}
        return {"name": self.name, "kind": self.kind, "protocol": self.protocol, "uid": self.uid, **caps}


def normalize_name(text: str) -> str:
    """Case- and separator-insensitive form: 'Living-Room_Light' -> 'living room light'."""
    return " ".join(re.sub(r"[\s_\-./']+", " ", text.lower()).split())


def check_topics(spec: DeviceSpec) -> None:
    """Raise ValueError when a topic cannot be used: wildcards or empty levels in a
    topic we publish on (paho would raise mid-command), wildcards in a topic we
    read (state is routed by exact topic, and ``#`` would hand the device every
    message on the broker)."""
    for topic in spec.publish_topics() + spec.subscribe_topics():
        if not isinstance(topic, str) or not topic:
            raise ValueError("empty topic")
        if "+" in topic or "#" in topic or "\0" in topic:
            raise ValueError(f"topic {topic!r} contains an MQTT wildcard (+ or #); a device topic must be exact")
        if len(topic.encode("utf-8")) > 65535:
            raise ValueError("topic longer than MQTT allows (65535 bytes)")
