"""Turn Home Assistant MQTT discovery announcements into :class:`DeviceSpec` objects.

Per entity: ``<prefix>/<component>/[<node_id>/]<object_id>/config``; per
device (Home Assistant 2024.11+): ``<prefix>/device/[<node_id>/]<object_id>/config``
with the entities under ``components`` (``cmps``) and the options outside it
shared by all of them. Keys may be abbreviated (the full table, generated from
Home Assistant's, is in ``data/ha_abbreviations.json``) and topics may use the
``~`` base. Components: ``light`` (schemas ``default``, ``json``,
``template``), ``switch``, ``climate``, ``select`` and ``media_player`` (this
plugin's own ``omniact_json`` schema: Home Assistant has no MQTT media player;
see docs/iot_mqtt.md). Templates are Jinja2 (:mod:`.templates`).

Zigbee2MQTT and Tasmota have their own modules (:mod:`.zigbee2mqtt`,
:mod:`.tasmota`); ``from_zigbee2mqtt`` is re-exported here.
"""

from __future__ import annotations

import json
import logging
from functools import lru_cache
from importlib import resources
from typing import Any, Callable, Optional

from .devices import AUDIO, CLIMATE, LIGHT, SELECT, SWITCH, Availability, DeviceSpec, StateField, check_topics
from .templates import Template, compile_template
from .zigbee2mqtt import from_zigbee2mqtt

log = logging.getLogger("omniact.iot_mqtt.discovery")

__all__ = ["COMPONENTS", "UnsupportedDevice", "expand", "from_homeassistant", "from_zigbee2mqtt",
           "parse_discovery_topic", "parse_homeassistant", "abbreviation_tables"]

COMPONENTS = {"light": LIGHT, "switch": SWITCH, "climate": CLIMATE, "select": SELECT, "media_player": AUDIO}
DEVICE_COMPONENT = "device"  # device-based discovery


@lru_cache(maxsize=1)
def abbreviation_tables() -> dict[str, dict[str, str]]:
    """Home Assistant's published abbreviation tables (entity, device, origin)."""
    text = resources.files("omniact_iot_mqtt").joinpath("data/ha_abbreviations.json").read_text("utf-8")
    data = json.loads(text)
    return {"abbreviations": data["abbreviations"], "device": data["device"], "origin": data["origin"]}



class UnsupportedDevice(ValueError):
    """An announcement this plugin cannot drive (wrong schema, bad template, bad topic)."""


def parse_discovery_topic(topic: str, prefix: str) -> Optional[tuple[str, str, str]]:
    """``(component, node_id, object_id)`` of a config topic, or None."""
    parts = topic.split("/")
    if parts[0] != prefix or parts[-1] != "config" or len(parts) not in (4, 5):
        return None
    if len(parts) == 4:
        return parts[1], "", parts[2]
    return parts[1], parts[2], parts[3]


def _rebase(value: str, base: Optional[str]) -> str:
    if not base:
        return value
    if value.startswith("~"):
        return base + value[1:]
    if value.endswith("~"):
        return value[:-1] + base
    return value


def expand(config: dict[str, Any]) -> dict[str, Any]:
    """Undo abbreviations (device and origin blocks with their own tables) and
    the ``~`` base topic, recursively for nested objects."""
    tables = abbreviation_tables()
    base = config.get("~")
    out: dict[str, Any] = {}
    for key, value in config.items():
        key = tables["abbreviations"].get(key, key)
        if key in ("device", "origin") and isinstance(value, dict):
            value = {tables[key].get(k, k): v for k, v in value.items()}
        elif isinstance(value, dict):
            value = expand(value)
        elif isinstance(value, list):
            value = [expand(v) if isinstance(v, dict) else v for v in value]
        if isinstance(value, str) and key.endswith("topic"):
            value = _rebase(value, base)
        out[key] = value
    for entry in out.get("availability", []) or []:  # list entries inherit the base topic too
        if isinstance(entry, dict) and isinstance(entry.get("topic"), str):
            entry["topic"] = _rebase(entry["topic"], base)
    return out


def from_homeassistant(topic: str, payload: bytes, prefix: str) -> Optional[DeviceSpec]:
    """The device of a single-entity announcement; None for other components.
    Raises UnsupportedDevice (with the reason) for announcements it cannot drive."""
    specs, problems = parse_homeassistant(topic, payload, prefix)
    if problems:
        raise UnsupportedDevice(problems[0])
    return specs[0] if specs else None


def parse_homeassistant(topic: str, payload: bytes, prefix: str) -> tuple[list[DeviceSpec], list[str]]:
    """The devices one discovery message announces, and why any part of it was
    not usable (each reason names the topic). Other components give ``([], [])``."""
    where = parse_discovery_topic(topic, prefix)
    if where is None:
        return [], []
    component, node_id, object_id = where
    if component != DEVICE_COMPONENT and component not in COMPONENTS:
        return [], []
    try:
        raw = json.loads(payload.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        return [], [f"{topic}: payload is not JSON ({exc})"]
    if not isinstance(raw, dict):
        return [], [f"{topic}: payload is not a JSON object"]
    if component != DEVICE_COMPONENT:
        try:
            return [_entity(component, expand(raw), topic, node_id, object_id)], []
        except UnsupportedDevice as exc:
            return [], [str(exc)]
    return _device_based(raw, topic, node_id, object_id)


def _device_based(raw: dict[str, Any], topic: str, node_id: str,
                  object_id: str) -> tuple[list[DeviceSpec], list[str]]:
    components = raw.get("cmps", raw.get("components"))
    if not isinstance(components, dict) or not components:
        return [], [f"{topic}: device discovery without 'components' (cmps)"]
    shared = {k: v for k, v in raw.items() if k not in ("cmps", "components")}
    specs: list[DeviceSpec] = []
    problems: list[str] = []
    for cid, comp in components.items():
        if not isinstance(comp, dict):
            problems.append(f"{topic}: component {cid!r} is not an object")
            continue
        cfg = expand({**shared, **comp})
        platform = cfg.get("platform")
        if platform not in COMPONENTS:
            continue  # a sensor, or a component being removed ({"p": "light"} alone still has a platform)
        if set(comp) <= {"p", "platform"}:
            continue  # HA: a component reduced to its platform is removed
        try:
            specs.append(_entity(str(platform), cfg, topic, node_id, f"{object_id}_{cid}"))
        except UnsupportedDevice as exc:
            problems.append(f"{exc} (component {cid!r})")
    return specs, problems


def _entity(component: str, cfg: dict[str, Any], topic: str, node_id: str, object_id: str) -> DeviceSpec:
    kind = COMPONENTS[component]
    uid = str(cfg.get("unique_id") or f"{component}.{node_id + '.' if node_id else ''}{object_id}")
    name, aliases = _names(cfg, object_id)
    build: Callable[[dict[str, Any]], DeviceSpec] = {
        LIGHT: _light, SWITCH: _switch, CLIMATE: _climate, SELECT: _select, AUDIO: _audio}[kind]
    try:
        spec = build(cfg)
        spec.availability = _availability(cfg)
        spec.uid, spec.name, spec.aliases = uid, name, aliases
        spec.availability_mode = str(cfg.get("availability_mode", "latest"))
        spec.source_topic = topic
        check_topics(spec)
    except (KeyError, ValueError, TypeError) as exc:  # TemplateError is a ValueError
        reason = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        raise UnsupportedDevice(f"{topic}: {reason}") from None
    return spec


def _availability(cfg: dict[str, Any]) -> tuple[Availability, ...]:
    default_on = str(cfg.get("payload_available", "online"))
    default_off = str(cfg.get("payload_not_available", "offline"))
    out: list[Availability] = []
    if cfg.get("availability_topic"):
        out.append(Availability(cfg["availability_topic"], default_on, default_off,
                                compile_template(cfg.get("availability_template"))))
    for entry in cfg.get("availability", []) or []:
        if isinstance(entry, dict) and entry.get("topic"):
            out.append(Availability(entry["topic"], str(entry.get("payload_available", "online")),
                                    str(entry.get("payload_not_available", "offline")),
                                    compile_template(entry.get("value_template"))))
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


def _need(cfg: dict[str, Any], key: str) -> str:
    value = cfg.get(key)
    if not isinstance(value, str) or not value:
        raise KeyError(f"missing {key!r}")
    return value


def _field(attribute: str, topic: Optional[str], template: Any, fields: dict[str, list[StateField]],
           values: tuple[tuple[str, str], ...] = ()) -> None:
    if topic:
        fields.setdefault(topic, []).append(StateField(attribute, template=compile_template(template), values=values))


def _frozen(fields: dict[str, list[StateField]]) -> dict[str, tuple[StateField, ...]]:
    return {t: tuple(f) for t, f in fields.items()}


def _templates(cfg: dict[str, Any], names: dict[str, str]) -> dict[str, Template]:
    """Command templates: our attribute -> compiled config template."""
    out = {}
    for attr, key in names.items():
        tpl = compile_template(cfg.get(key))
        if tpl is not None:
            out[attr] = tpl
    return out


# -- light -------------------------------------------------------------------

_COLOR_MODES = {"rgb", "rgbw", "rgbww", "hs", "xy"}


def _colour_caps(cfg: dict[str, Any], modes: list[str]) -> dict[str, Any]:
    caps: dict[str, Any] = {}
    if "color_temp" in modes or cfg.get("color_temp") is True:
        if cfg.get("color_temp_kelvin"):
            caps["color_temp"] = (1e6 / float(cfg.get("max_kelvin", 6535)), 1e6 / float(cfg.get("min_kelvin", 2000)))
            caps["_color_temp_kelvin"] = True
        else:
            caps["color_temp"] = (float(cfg.get("min_mireds", 153)), float(cfg.get("max_mireds", 500)))
    if _COLOR_MODES & set(modes) or cfg.get("rgb") is True:
        caps["color"] = True
    return caps


def _light(cfg: dict[str, Any]) -> DeviceSpec:
    schema = cfg.get("schema", "default")
    build = {"json": _light_json, "default": _light_default, "template": _light_template}.get(schema)
    if build is None:
        raise ValueError(f"light schema {schema!r} is not one of Home Assistant's (default, json, template)")
    return build(cfg)


def _light_json(cfg: dict[str, Any]) -> DeviceSpec:
    modes = [str(m) for m in cfg.get("supported_color_modes") or []]
    dimmable = bool(cfg.get("brightness")) or any(m != "onoff" for m in modes)
    state_topic = cfg.get("state_topic")
    fields = {state_topic: (StateField("*", json_object=True),)} if state_topic else {}
    return DeviceSpec(
        kind=LIGHT, uid="", name="", protocol="homeassistant", command_topic=_need(cfg, "command_topic"),
        state_fields=fields, schema="json",
        capabilities={"dimmable": dimmable, "brightness_scale": int(cfg.get("brightness_scale", 255)),
                      **_colour_caps(cfg, modes)},
    )


def _onoff(cfg: dict[str, Any], on_key: str = "state_on", off_key: str = "state_off") -> tuple[tuple[str, str], ...]:
    on = str(cfg.get("payload_on", "ON"))
    off = str(cfg.get("payload_off", "OFF"))
    return ((str(cfg.get(on_key, on)), "ON"), (str(cfg.get(off_key, off)), "OFF"))


def _light_default(cfg: dict[str, Any]) -> DeviceSpec:
    fields: dict[str, list[StateField]] = {}
    _field("state", cfg.get("state_topic"), cfg.get("state_value_template"), fields, _onoff(cfg, "payload_on", "payload_off"))
    _field("brightness", cfg.get("brightness_state_topic"), cfg.get("brightness_value_template"), fields)
    _field("color_temp", cfg.get("color_temp_state_topic"), cfg.get("color_temp_value_template"), fields)
    _field("color", cfg.get("rgb_state_topic"), cfg.get("rgb_value_template"), fields)
    topics = {attr: cfg[key] for attr, key in (("brightness", "brightness_command_topic"),
                                                ("color_temp", "color_temp_command_topic"),
                                                ("color", "rgb_command_topic")) if cfg.get(key)}
    modes = [str(m) for m in cfg.get("supported_color_modes") or []]
    caps: dict[str, Any] = {"dimmable": "brightness" in topics, "brightness_scale": int(cfg.get("brightness_scale", 255)),
                            "payload_on": str(cfg.get("payload_on", "ON")), "payload_off": str(cfg.get("payload_off", "OFF")),
                            "on_command_type": str(cfg.get("on_command_type", "last"))}
    if "color_temp" in topics:
        caps.update(_colour_caps(cfg, [*modes, "color_temp"]))
    if "color" in topics:
        caps["color"] = True
    return DeviceSpec(
        kind=LIGHT, uid="", name="", protocol="homeassistant", command_topic=_need(cfg, "command_topic"),
        state_fields=_frozen(fields), command_topics=topics, schema="default", capabilities=caps,
        command_templates=_templates(cfg, {"brightness": "brightness_command_template",
                                           "color_temp": "color_temp_command_template",
                                           "color": "rgb_command_template"}),
    )


def _light_template(cfg: dict[str, Any]) -> DeviceSpec:
    on_tpl, off_tpl = compile_template(_need(cfg, "command_on_template")), compile_template(_need(cfg, "command_off_template"))
    if on_tpl is None or off_tpl is None:
        raise ValueError("command_on_template and command_off_template must be templates")
    fields: dict[str, list[StateField]] = {}
    st = cfg.get("state_topic")
    _field("state", st, cfg.get("state_template"), fields, (("on", "ON"), ("off", "OFF")))
    _field("brightness", st, cfg.get("brightness_template"), fields)
    _field("color_temp", st, cfg.get("color_temp_template"), fields)
    caps: dict[str, Any] = {"dimmable": bool(cfg.get("brightness_template")) or "brightness" in on_tpl.source,
                            "brightness_scale": 255}
    if cfg.get("color_temp_template") or "color_temp" in on_tpl.source:
        caps["color_temp"] = (float(cfg.get("min_mireds", 153)), float(cfg.get("max_mireds", 500)))
    return DeviceSpec(kind=LIGHT, uid="", name="", protocol="homeassistant", command_topic=_need(cfg, "command_topic"),
                      state_fields=_frozen(fields), schema="template", capabilities=caps,
                      command_templates={"on": on_tpl, "off": off_tpl})


# -- switch, climate, select, media player -------------------------------------

def _switch(cfg: dict[str, Any]) -> DeviceSpec:
    fields: dict[str, list[StateField]] = {}
    _field("state", cfg.get("state_topic"), cfg.get("value_template"), fields, _onoff(cfg))
    return DeviceSpec(kind=SWITCH, uid="", name="", protocol="homeassistant", command_topic=_need(cfg, "command_topic"),
                      state_fields=_frozen(fields), schema="default",
                      command_templates=_templates(cfg, {"state": "command_template"}),
                      capabilities={"payload_on": str(cfg.get("payload_on", "ON")),
                                    "payload_off": str(cfg.get("payload_off", "OFF")),
                                    "device_class": str(cfg.get("device_class") or "switch")})


def _climate(cfg: dict[str, Any]) -> DeviceSpec:
    fields: dict[str, list[StateField]] = {}
    commands: dict[str, str] = {}
    for attr in ("mode", "temperature", "fan_mode"):
        if cfg.get(f"{attr}_command_topic"):
            commands[attr] = cfg[f"{attr}_command_topic"]
        _field(attr, cfg.get(f"{attr}_state_topic"), cfg.get(f"{attr}_state_template"), fields)
    _field("current_temperature", cfg.get("current_temperature_topic"), cfg.get("current_temperature_template"), fields)
    if cfg.get("power_command_topic"):
        commands["power"] = cfg["power_command_topic"]
    if "mode" not in commands:
        raise KeyError("missing 'mode_command_topic'")
    return DeviceSpec(
        kind=CLIMATE, uid="", name="", protocol="homeassistant", command_topic=commands["mode"],
        command_topics=commands, state_fields=_frozen(fields),
        command_templates=_templates(cfg, {"mode": "mode_command_template", "temperature": "temperature_command_template",
                                           "fan_mode": "fan_mode_command_template", "power": "power_command_template"}),
        capabilities={
            "modes": list(cfg.get("modes", ["auto", "off", "cool", "heat", "dry", "fan_only"])),
            "fan_modes": list(cfg.get("fan_modes", ["auto", "low", "medium", "high"])),
            "min_temp": float(cfg.get("min_temp", 7)),
            "max_temp": float(cfg.get("max_temp", 35)),
            "temp_step": float(cfg.get("temp_step", cfg.get("precision", 1) or 1)),
            "temperature_unit": str(cfg.get("temperature_unit", "C")),
            "payload_on": str(cfg.get("payload_on", "ON")), "payload_off": str(cfg.get("payload_off", "OFF")),
        },
    )


def _select(cfg: dict[str, Any]) -> DeviceSpec:
    options = cfg.get("options")
    if not isinstance(options, list) or not options:
        raise KeyError("missing 'options'")
    fields: dict[str, list[StateField]] = {}
    _field("option", cfg.get("state_topic"), cfg.get("value_template"), fields)
    return DeviceSpec(kind=SELECT, uid="", name="", protocol="homeassistant",
                      command_topic=_need(cfg, "command_topic"), state_fields=_frozen(fields),
                      command_templates=_templates(cfg, {"option": "command_template"}),
                      capabilities={"options": [str(o) for o in options]})


def _audio(cfg: dict[str, Any]) -> DeviceSpec:
    if cfg.get("schema") != "omniact_json":
        raise ValueError("media_player: only this plugin's \"omniact_json\" schema (docs/iot_mqtt.md) is supported; "
                         "Home Assistant has no MQTT media player")
    st = cfg.get("state_topic")
    fields = {st: (StateField("*", json_object=True),)} if st else {}
    return DeviceSpec(kind=AUDIO, uid="", name="", protocol="homeassistant",
                      command_topic=_need(cfg, "command_topic"), state_fields=fields,
                      capabilities={"audio_types": [str(s) for s in cfg.get("source_list", [])],
                                    "tracks": {str(k): [str(t) for t in v]
                                               for k, v in (cfg.get("tracks") or {}).items()}})

