"""Tasmota's native discovery and topics (Tasmota 9.2+ replaced its Home
Assistant discovery with this; SetOption19 0, the default).

``tasmota/discovery/<MAC>/config`` (retained) describes the device: ``t`` its
topic, ``ft`` the full-topic pattern (``%prefix%/%topic%/``), ``tp`` the three
prefixes (cmnd, stat, tele), ``rl`` one relay type per output (1 relay, 2
light), ``fn`` friendly names, ``lt_st`` the light subtype (1 dimmer, 2 CT,
3 RGB, 4 RGBW, 5 RGBCW), ``onln``/``ofln`` the LWT words, ``so`` SetOptions.

A command goes to ``cmnd/<t>/POWER<n>`` (``Dimmer``, ``CT``, ``Color``); the
device answers on ``stat/<t>/RESULT`` (``{"POWER": "ON"}``) and, with
SetOption4, on ``stat/<t>/POWER<n>``. Only those answers confirm a command:
``tele/<t>/STATE`` is periodic telemetry, read for the state but never taken
as the answer to a command. ``cmnd/<t>/STATE`` asks for the full state.
"""

from __future__ import annotations

import json
from typing import Any

from .devices import LIGHT, SWITCH, Availability, DeviceSpec, StateField, check_topics

__all__ = ["from_tasmota", "parse_tasmota_topic"]

_LIGHT_KEYS = (("Dimmer", "brightness"), ("CT", "color_temp"), ("Color", "color"))


def parse_tasmota_topic(topic: str, prefix: str) -> bool:
    parts = topic.split("/")
    return len(parts) == len(prefix.split("/")) + 2 and topic.startswith(prefix + "/") and parts[-1] == "config"


def _full(cfg: dict[str, Any], prefix_index: int) -> str:
    """The full topic for one prefix, without the trailing slash."""
    prefixes = cfg.get("tp") or ["cmnd", "stat", "tele"]
    pattern = str(cfg.get("ft") or "%prefix%/%topic%/")
    text = (pattern.replace("%prefix%", str(prefixes[prefix_index])).replace("%topic%", str(cfg["t"]))
            .replace("%hostname%", str(cfg.get("hn", ""))).replace("%id%", str(cfg.get("mac", ""))[-6:]))
    return text.rstrip("/")


def from_tasmota(topic: str, payload: bytes) -> list[DeviceSpec]:
    """The relays (as switches) and the light of one Tasmota device.
    Raises ValueError with the reason for a config it cannot use."""
    try:
        cfg = json.loads(payload.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{topic}: payload is not JSON ({exc})") from None
    if not isinstance(cfg, dict) or not cfg.get("t"):
        raise ValueError(f"{topic}: not a Tasmota discovery config (no 't' topic)")
    cmnd, stat, tele = (_full(cfg, i) for i in range(3))
    relays = [int(r) for r in cfg.get("rl") or []]
    outputs = [i for i, r in enumerate(relays) if r in (1, 2)]
    names = cfg.get("fn") or []
    device_name = str(cfg.get("dn") or cfg["t"])
    mac = str(cfg.get("mac") or cfg["t"])
    setoption4 = str((cfg.get("so") or {}).get("4", 0)) == "1"
    avail = (Availability(f"{tele}/LWT", str(cfg.get("onln", "Online")), str(cfg.get("ofln", "Offline"))),)
    light_subtype = int(cfg.get("lt_st") or 0)
    specs: list[DeviceSpec] = []
    for i in outputs:
        key = "POWER" if len(outputs) == 1 else f"POWER{i + 1}"
        label = names[i] if i < len(names) and names[i] else (device_name if len(outputs) == 1 else f"{device_name} {i + 1}")
        is_light = relays[i] == 2 and light_subtype > 0
        renames = [(key, "state")] + (list(_LIGHT_KEYS[: _light_keys(light_subtype)]) if is_light else [])
        result = f"{stat}/RESULT"
        fields: dict[str, tuple[StateField, ...]] = {
            result: (StateField("*", json_object=True, rename=tuple(renames)),),
            f"{tele}/STATE": (StateField("*", json_object=True, rename=tuple(renames)),),
        }
        confirm = {result}
        if setoption4:  # answers come as stat/<t>/POWER<n> "ON" instead of RESULT
            fields[f"{stat}/{key}"] = (StateField("state"),)
            confirm.add(f"{stat}/{key}")
        caps: dict[str, Any] = {"device": device_name, "relay": i + 1}
        topics: dict[str, str] = {}
        if is_light:
            caps.update(dimmable=True, brightness_scale=100)
            topics["brightness"] = f"{cmnd}/Dimmer"
            if light_subtype in (2, 5):
                caps["color_temp"] = (153.0, 500.0)
                topics["color_temp"] = f"{cmnd}/CT"
            if light_subtype >= 3:
                caps["color"] = True
                topics["color"] = f"{cmnd}/Color"
        spec = DeviceSpec(
            kind=LIGHT if is_light else SWITCH, uid=f"tasmota:{mac}:{i + 1}", name=str(label), protocol="tasmota",
            aliases=tuple(sorted({device_name, str(cfg["t"])} - {str(label)})) if len(outputs) == 1 else (),
            command_topic=f"{cmnd}/{key}", command_topics=topics, state_fields=fields, availability=avail,
            schema="tasmota", capabilities=caps, get_request=(f"{cmnd}/STATE", ""),
            confirm_topics=frozenset(confirm), source_topic=topic,
        )
        check_topics(spec)
        specs.append(spec)
    return specs


def _light_keys(subtype: int) -> int:
    """How many of Dimmer, CT, Color a light of this subtype reports."""
    return 3 if subtype >= 3 else (2 if subtype == 2 else 1)
