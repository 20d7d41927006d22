"""Turn discovery announcements into :class:`DeviceSpec` objects.

Home Assistant MQTT discovery: ``<prefix>/<component>/[<node_id>/]<object_id>/config``
with a JSON payload (abbreviated keys and the ``~`` base topic included), for
``light`` (JSON schema), ``climate``, ``select`` and ``media_player`` (this
plugin's JSON convention, see docs/iot_mqtt.md). Zigbee2MQTT: the retained
device list on ``<base>/bridge/devices``; lights only.
"""

from __future__ import annotations

import json
import logging
from typing import Any, Optional

from .devices import AUDIO, CLIMATE, LIGHT, SELECT, Availability, DeviceSpec, StateField, template_key

log = logging.getLogger("omniact.iot_mqtt.discovery")

COMPONENTS = {"light": LIGHT, "climate": CLIMATE, "select": SELECT, "media_player": AUDIO}

# Home Assistant's published abbreviations, for the keys this plugin reads.
ABBREVIATIONS = {
    "avty": "availability", "avty_mode": "availability_mode", "avty_t": "availability_topic",
    "avty_tpl": "availability_template", "pl_avail": "payload_available",
    "pl_not_avail": "payload_not_available", "val_tpl": "value_template", "t": "topic",
    "cmd_t": "command_topic", "cmd_tpl": "command_template", "stat_t": "state_topic",
    "bri_scl": "brightness_scale", "sup_clrm": "supported_color_modes", "uniq_id": "unique_id",
    "obj_id": "object_id", "dev": "device", "ids": "identifiers", "mf": "manufacturer", "mdl": "model",
    "mode_cmd_t": "mode_command_topic", "mode_stat_t": "mode_state_topic",
    "mode_stat_tpl": "mode_state_template", "temp_cmd_t": "temperature_command_topic",
    "temp_stat_t": "temperature_state_topic", "temp_stat_tpl": "temperature_state_template",
    "fan_mode_cmd_t": "fan_mode_command_topic", "fan_mode_stat_t": "fan_mode_state_topic",
    "fan_mode_stat_tpl": "fan_mode_state_template", "curr_temp_t": "current_temperature_topic",
    "curr_temp_tpl": "current_temperature_template", "temp_unit": "temperature_unit",
    "ops": "options", "min_temp": "min_temp", "max_temp": "max_temp", "temp_step": "temp_step",
    "fan_modes": "fan_modes", "modes": "modes",
}


class UnsupportedDevice(ValueError):
    """An announcement this plugin cannot drive (wrong schema, odd templates)."""


def parse_discovery_topic(topic: str, prefix: str) -> Optional[tuple[str, str, str]]:
    """``(component, node_id, object_id)`` of a config topic, or None."""
    parts = topic.split("/")
    if parts[0] != prefix or parts[-1] != "config" or len(parts) not in (4, 5):
        return None
    if len(parts) == 4:
        return parts[1], "", parts[2]
    return parts[1], parts[2], parts[3]


def expand(config: dict[str, Any]) -> dict[str, Any]:
    """Undo abbreviations and the ``~`` base topic, recursively for nested objects."""
    base = config.get("~")
    out: dict[str, Any] = {}
    for key, value in config.items():
        key = ABBREVIATIONS.get(key, key)
        if isinstance(value, dict):
            value = expand(value)
        elif isinstance(value, list):
            value = [expand(v) if isinstance(v, dict) else v for v in value]
        if isinstance(value, str) and base and (key.endswith("topic") or key == "topic"):
            if value.startswith("~"):
                value = base + value[1:]
            elif value.endswith("~"):
                value = value[:-1] + base
        out[key] = value
    if base:  # availability list entries inherit the base topic too
        for entry in out.get("availability", []) or []:
            if isinstance(entry, dict) and isinstance(entry.get("topic"), str):
                t = entry["topic"]
                entry["topic"] = base + t[1:] if t.startswith("~") else (t[:-1] + base if t.endswith("~") else t)
    return out


def _availability(cfg: dict[str, Any]) -> tuple[Availability, ...]:
    default_on = str(cfg.get("payload_available", "online"))
    default_off = str(cfg.get("payload_not_available", "offline"))
    out: list[Availability] = []
    if cfg.get("availability_topic"):
        out.append(Availability(cfg["availability_topic"], default_on, default_off,
                                template_key(cfg.get("availability_template"))))
    for entry in cfg.get("availability", []) or []:
        if isinstance(entry, dict) and entry.get("topic"):
            out.append(Availability(entry["topic"], str(entry.get("payload_available", "online")),
                                    str(entry.get("payload_not_available", "offline")),
                                    template_key(entry.get("value_template"))))
    return tuple(out)


def _names(cfg: dict[str, Any], object_id: str) -> tuple[str, tuple[str, ...]]:
    """Home Assistant's friendly name (device name + entity name) and aliases."""
    device = cfg.get("device") or {}
    dev_name = device.get("name") if isinstance(device, dict) else None
    ent_name = cfg.get("name")
    if dev_name and ent_name and ent_name != dev_name:
        name = f"{dev_name} {ent_name}"
    else:
        name = ent_name or dev_name or object_id
    aliases = {str(a) for a in (ent_name, dev_name, object_id, cfg.get("object_id")) if a}
    aliases.discard(name)
    return str(name), tuple(sorted(aliases))


def from_homeassistant(topic: str, payload: bytes, prefix: str) -> Optional[DeviceSpec]:
    """A device from one discovery message; None for other components.

    Raises UnsupportedDevice (with the reason) for announcements it cannot drive.
    """
    where = parse_discovery_topic(topic, prefix)
    if where is None:
        return None
    component, node_id, object_id = where
    kind = COMPONENTS.get(component)
    if kind is None:
        return None
    try:
        raw = json.loads(payload.decode("utf-8"))
    except ValueError as exc:
        raise UnsupportedDevice(f"{topic}: payload is not JSON ({exc})") from None
    if not isinstance(raw, dict):
        raise UnsupportedDevice(f"{topic}: payload is not a JSON object")
    cfg = expand(raw)
    uid = str(cfg.get("unique_id") or f"{component}.{node_id + '.' if node_id else ''}{object_id}")
    name, aliases = _names(cfg, object_id)
    try:
        build = {LIGHT: _ha_light, CLIMATE: _ha_climate, SELECT: _ha_select, AUDIO: _ha_audio}[kind]
        spec = build(cfg, topic)
        avail = _availability(cfg)
    except (KeyError, ValueError) as exc:
        raise UnsupportedDevice(f"{topic}: {exc}") from None
    spec.uid, spec.name, spec.aliases, spec.availability = uid, name, aliases, avail
    spec.availability_mode = str(cfg.get("availability_mode", "latest"))
    spec.source_topic = topic
    return spec


def _need(cfg: dict[str, Any], key: str) -> str:
    value = cfg.get(key)
    if not isinstance(value, str) or not value:
        raise KeyError(f"missing {key!r}")
    return value


def _ha_light(cfg: dict[str, Any], topic: str) -> DeviceSpec:
    if cfg.get("schema") != "json":
        raise ValueError("only the JSON schema light (\"schema\": \"json\") is supported")
    modes = cfg.get("supported_color_modes") or []
    dimmable = bool(cfg.get("brightness")) or any(m != "onoff" for m in modes)
    state_topic = cfg.get("state_topic")
    fields = {state_topic: (StateField("*", json_object=True),)} if state_topic else {}
    return DeviceSpec(
        kind=LIGHT, uid="", name="", protocol="homeassistant", command_topic=_need(cfg, "command_topic"),
        state_fields=fields,
        capabilities={"dimmable": dimmable, "brightness_scale": int(cfg.get("brightness_scale", 255))},
    )


def _ha_climate(cfg: dict[str, Any], topic: str) -> DeviceSpec:
    fields: dict[str, list[StateField]] = {}
    commands: dict[str, str] = {}
    for attr in ("mode", "temperature", "fan_mode", "current_temperature"):
        cmd = cfg.get(f"{attr}_command_topic")
        if cmd:
            commands[attr] = cmd
        current = attr == "current_temperature"  # HA names this one differently
        st = cfg.get("current_temperature_topic" if current else f"{attr}_state_topic")
        if st:
            tpl = cfg.get("current_temperature_template" if current else f"{attr}_state_template")
            fields.setdefault(st, []).append(StateField(attr, key=template_key(tpl)))
    if "mode" not in commands:
        raise KeyError("missing 'mode_command_topic'")
    return DeviceSpec(
        kind=CLIMATE, uid="", name="", protocol="homeassistant", command_topic=commands["mode"],
        command_topics=commands, state_fields={t: tuple(f) for t, f in fields.items()},
        capabilities={
            "modes": list(cfg.get("modes", ["auto", "off", "cool", "heat", "dry", "fan_only"])),
            "fan_modes": list(cfg.get("fan_modes", ["auto", "low", "medium", "high"])),
            "min_temp": float(cfg.get("min_temp", 7)),
            "max_temp": float(cfg.get("max_temp", 35)),
            "temp_step": float(cfg.get("temp_step", cfg.get("precision", 1) or 1)),
            "temperature_unit": str(cfg.get("temperature_unit", "C")),
        },
    )


def _ha_select(cfg: dict[str, Any], topic: str) -> DeviceSpec:
    options = cfg.get("options")
    if not isinstance(options, list) or not options:
        raise KeyError("missing 'options'")
    st = cfg.get("state_topic")
    fields = {st: (StateField("option", key=template_key(cfg.get("value_template"))),)} if st else {}
    if cfg.get("command_template"):
        raise ValueError("select command_template is not supported (raw option payloads only)")
    return DeviceSpec(kind=SELECT, uid="", name="", protocol="homeassistant",
                      command_topic=_need(cfg, "command_topic"), state_fields=fields,
                      capabilities={"options": [str(o) for o in options]})


def _ha_audio(cfg: dict[str, Any], topic: str) -> DeviceSpec:
    if cfg.get("schema") != "omniact_json":
        raise ValueError("media_player: only the \"omniact_json\" schema (docs/iot_mqtt.md) is supported")
    st = cfg.get("state_topic")
    fields = {st: (StateField("*", json_object=True),)} if st else {}
    return DeviceSpec(kind=AUDIO, uid="", name="", protocol="homeassistant",
                      command_topic=_need(cfg, "command_topic"), state_fields=fields,
                      capabilities={"audio_types": [str(s) for s in cfg.get("source_list", [])],
                                    "tracks": {str(k): [str(t) for t in v]
                                               for k, v in (cfg.get("tracks") or {}).items()}})


def from_zigbee2mqtt(payload: bytes, base: str) -> list[DeviceSpec]:
    """Lights in Zigbee2MQTT's retained ``<base>/bridge/devices`` list."""
    if not payload:
        return []
    try:
        devices = json.loads(payload.decode("utf-8"))
    except ValueError:
        log.warning("%s/bridge/devices is not JSON; ignored", base)
        return []
    out: list[DeviceSpec] = []
    for dev in devices if isinstance(devices, list) else []:
        if not isinstance(dev, dict) or not dev.get("friendly_name"):
            continue
        exposes = ((dev.get("definition") or {}).get("exposes")) or []
        light = next((e for e in exposes if isinstance(e, dict) and e.get("type") == "light"), None)
        if light is None:
            continue
        features = {f.get("property") or f.get("name"): f for f in light.get("features", []) if isinstance(f, dict)}
        fn = str(dev["friendly_name"])
        bri = features.get("brightness") or {}
        out.append(DeviceSpec(
            kind=LIGHT, uid=str(dev.get("ieee_address") or fn), name=fn, protocol="zigbee2mqtt",
            command_topic=f"{base}/{fn}/set",
            state_fields={f"{base}/{fn}": (StateField("*", json_object=True),)},
            availability=(Availability(f"{base}/{fn}/availability"),),
            capabilities={"dimmable": "brightness" in features,
                          "brightness_scale": int(bri.get("value_max", 254))},
            source_topic=f"{base}/bridge/devices",
        ))
    return out
