"""Encode a wanted state as the publishes one device understands.

``want`` uses this plugin's attribute names in the device's own units:
``state`` ("ON"/"OFF"), ``brightness`` (0..brightness_scale), ``color_temp``
(mireds) and ``color`` (``{"r", "g", "b"}``). How they travel depends on the
device's ``schema`` (see :class:`DeviceSpec`):

- ``json``: one JSON object on the command topic (Home Assistant's JSON
  schema, Zigbee2MQTT; keys renamed for multi-endpoint devices: ``state_l1``);
- ``default``: Home Assistant's default light schema and its switch:
  ``payload_on``/``payload_off`` on the command topic, each style on its own
  topic, ordered by ``on_command_type``;
- ``template``: Home Assistant's template schema: ``command_on_template`` /
  ``command_off_template`` rendered with ``state``, ``brightness``,
  ``color_temp``, ``red``, ``green``, ``blue``;
- ``tasmota``: ``cmnd/<topic>/POWER<n>``, ``Dimmer``, ``CT``, ``Color``.
"""

from __future__ import annotations

from typing import Any, Optional

from .devices import DeviceSpec
from .templates import TemplateError

Publish = tuple[str, Any]

__all__ = ["Publish", "encode", "render_command"]

_STYLES = ("brightness", "color_temp", "color")


class CommandError(ValueError):
    """The device's command template could not be rendered for this value."""


def render_command(spec: DeviceSpec, attribute: str, value: Any, **variables: Any) -> str:
    """A raw command payload: the attribute's ``*_command_template`` rendered
    with ``value`` (and any extra variables), else the value as text."""
    template = spec.command_templates.get(attribute)
    if template is None:
        return value if isinstance(value, str) else _text(value)
    try:
        text = template.render(value=value, **variables)
    except TemplateError as exc:
        raise CommandError(f"{spec.name}: {exc}") from None
    return text or ""


def _text(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    if isinstance(value, dict) and {"r", "g", "b"} <= set(value):
        return f"{value['r']},{value['g']},{value['b']}"
    return str(value)


def encode(spec: DeviceSpec, want: dict[str, Any]) -> list[Publish]:
    """The publishes (topic, payload) that ask ``spec`` for ``want``."""
    build = {"json": _json, "default": _default, "template": _template, "tasmota": _tasmota}.get(spec.schema)
    if build is None:
        raise CommandError(f"{spec.name}: schema {spec.schema!r} takes no state commands")
    return build(spec, want)


def _json(spec: DeviceSpec, want: dict[str, Any]) -> list[Publish]:
    keys: dict[str, str] = spec.capabilities.get("_command_keys", {})
    payload: dict[str, Any] = {}
    for attr, value in want.items():
        payload[keys.get(attr, attr)] = value
    return [(spec.command_topic, payload)]


def _default(spec: DeviceSpec, want: dict[str, Any]) -> list[Publish]:
    caps = spec.capabilities
    power: list[Publish] = []
    if "state" in want:
        word = caps.get("payload_on", "ON") if want["state"] == "ON" else caps.get("payload_off", "OFF")
        power = [(spec.command_topic, render_command(spec, "state", word))]
    if want.get("state") == "OFF":
        return power
    styles: list[Publish] = []
    for attr in _STYLES:
        if attr in want and attr in spec.command_topics:
            value = want[attr]
            extra = _rgb(value) if attr == "color" else {}
            styles.append((spec.command_topics[attr], render_command(spec, attr, _text(value) if extra else value,
                                                                     **extra)))
    on_type = caps.get("on_command_type", "last")
    if on_type == "brightness" and any(t == spec.command_topics.get("brightness") for t, _ in styles):
        return styles  # the brightness command turns it on
    return power + styles if on_type == "first" else styles + power


def _template(spec: DeviceSpec, want: dict[str, Any]) -> list[Publish]:
    on = want.get("state") != "OFF"
    template = spec.command_templates.get("on" if on else "off")
    if template is None:
        raise CommandError(f"{spec.name}: no command_{'on' if on else 'off'}_template")
    variables: dict[str, Any] = {"state": "on" if on else "off"}
    if on:
        for attr in ("brightness", "color_temp"):
            if attr in want:
                variables[attr] = want[attr]
        if "color" in want:
            variables.update(_rgb(want["color"]))
    try:
        payload = template.render(**variables)
    except TemplateError as exc:
        raise CommandError(f"{spec.name}: {exc}") from None
    return [(spec.command_topic, payload or "")]


def _tasmota(spec: DeviceSpec, want: dict[str, Any]) -> list[Publish]:
    out: list[Publish] = []
    for attr in _STYLES:  # Dimmer/CT/Color first: each also switches the light on
        if attr in want and attr in spec.command_topics and want.get("state") != "OFF":
            out.append((spec.command_topics[attr], _text(want[attr])))
    if "state" in want:
        out.append((spec.command_topic, want["state"]))
    return out


def _rgb(value: Optional[dict[str, Any]]) -> dict[str, Any]:
    if not value:
        return {}
    return {"red": value["r"], "green": value["g"], "blue": value["b"]}
