"""Zigbee2MQTT devices from the bridge's retained topics.

``<base>/bridge/devices`` lists the devices and what they expose (lights and
switches, each endpoint of a multi-endpoint device on its own: ``state_l1``);
``<base>/bridge/groups`` the groups; ``<base>/bridge/info`` the configuration,
which says whether the availability feature is on (it is off by default, and
then no ``<base>/<name>/availability`` message ever comes). State is not
retained by default, so each device gets a ``<base>/<name>/get`` request that
makes it report.
"""

from __future__ import annotations

import json
import logging
from typing import Any, Optional

from .devices import LIGHT, SWITCH, Availability, DeviceSpec, StateField, check_topics

log = logging.getLogger("omniact.iot_mqtt.zigbee2mqtt")

__all__ = ["availability_settings", "from_zigbee2mqtt"]

_KINDS = {"light": LIGHT, "switch": SWITCH}
_READABLE = 4  # the "get" bit of an expose's access mask


def _json(payload: bytes, what: str) -> Any:
    if not payload:
        return None
    try:
        return json.loads(payload.decode("utf-8"))
    except (ValueError, UnicodeDecodeError):
        log.warning("%s is not JSON; ignored", what)
        return None


def availability_settings(info: Any) -> tuple[bool, dict[str, bool]]:
    """From ``bridge/info``: whether availability is on for all devices, and the
    per-device overrides (by IEEE address and friendly name). Zigbee2MQTT 1.x
    writes ``availability: true`` or an object; 2.x ``availability: {enabled: ...}``."""
    config = info.get("config") if isinstance(info, dict) else None
    if not isinstance(config, dict):
        return False, {}

    def enabled(value: Any) -> Optional[bool]:
        if isinstance(value, bool):
            return value
        if isinstance(value, dict):
            return bool(value.get("enabled", True))
        return None

    overall = bool(enabled(config.get("availability")))
    per_device: dict[str, bool] = {}
    for key, dev in (config.get("devices") or {}).items():
        if isinstance(dev, dict) and enabled(dev.get("availability")) is not None:
            flag = bool(enabled(dev["availability"]))
            per_device[str(key)] = flag
            if dev.get("friendly_name"):
                per_device[str(dev["friendly_name"])] = flag
    return overall, per_device


def _features(expose: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Feature name (without endpoint suffix) -> feature."""
    out: dict[str, dict[str, Any]] = {}
    for f in expose.get("features", []) or []:
        if isinstance(f, dict) and (f.get("name") or f.get("property")):
            out[str(f.get("name") or f.get("property"))] = f
    return out


def _spec_for(dev_name: str, uid: str, expose: dict[str, Any], base: str, endpoints: int,
              required: bool, with_availability: bool) -> Optional[DeviceSpec]:
    kind = _KINDS.get(str(expose.get("type")))
    if kind is None:
        return None
    features = _features(expose)
    state = features.get("state")
    if state is None:
        return None
    endpoint = expose.get("endpoint")
    keys = {attr: str(f.get("property") or attr) for attr, f in features.items()
            if attr in ("state", "brightness", "color_temp", "color_xy", "color_hs")}
    for colour in ("color_xy", "color_hs"):  # both are set and reported under "color"
        if colour in keys:
            keys["color"] = keys.pop(colour).replace(colour, "color")
    topic = f"{base}/{dev_name}"
    rename = tuple((prop, attr) for attr, prop in keys.items())
    caps: dict[str, Any] = {"_command_keys": keys}
    if kind == LIGHT:
        bri = features.get("brightness") or {}
        caps.update(dimmable="brightness" in features, brightness_scale=int(bri.get("value_max", 254)))
        ct = features.get("color_temp")
        if ct:
            caps["color_temp"] = (float(ct.get("value_min", 150)), float(ct.get("value_max", 500)))
        if "color" in keys:
            caps["color"] = True
    readable = [p for a, p in keys.items() if a in ("state", "brightness", "color_temp")
                and int(features.get(a, {}).get("access", _READABLE)) & _READABLE]
    name = dev_name if endpoints <= 1 or not endpoint else f"{dev_name} {endpoint}"
    spec = DeviceSpec(
        kind=kind, uid=uid if not endpoint else f"{uid}/{endpoint}", name=name, protocol="zigbee2mqtt",
        command_topic=f"{topic}/set", schema="json",
        aliases=(f"{dev_name}_{endpoint}",) if endpoint and endpoints > 1 else (),
        state_fields={topic: (StateField("*", json_object=True, rename=rename),)},
        availability=(Availability(f"{topic}/availability"),) if with_availability else (),
        availability_required=required, capabilities=caps,
        get_request=(f"{topic}/get", json.dumps({p: "" for p in readable})) if readable else None,
        source_topic=f"{base}/bridge",
    )
    check_topics(spec)
    return spec


def from_zigbee2mqtt(payload: bytes, base: str, *, info: Any = None, groups: bytes = b"") -> list[DeviceSpec]:
    """Lights and switches in ``<base>/bridge/devices`` (and groups of them in
    ``groups``, the ``<base>/bridge/groups`` payload). ``info`` is the parsed
    ``bridge/info``: with availability on, a device must report online."""
    devices = _json(payload, f"{base}/bridge/devices")
    overall, per_device = availability_settings(info)
    out: list[DeviceSpec] = []
    members: dict[str, DeviceSpec] = {}  # ieee -> first spec, for groups
    for dev in devices if isinstance(devices, list) else []:
        if not isinstance(dev, dict) or not dev.get("friendly_name") or dev.get("type") == "Coordinator":
            continue
        if dev.get("disabled"):
            continue
        fn, ieee = str(dev["friendly_name"]), str(dev.get("ieee_address") or dev["friendly_name"])
        exposes = [e for e in ((dev.get("definition") or {}).get("exposes") or [])
                   if isinstance(e, dict) and e.get("type") in _KINDS]
        required = per_device.get(ieee, per_device.get(fn, overall))
        for expose in exposes:
            try:
                spec = _spec_for(fn, ieee, expose, base, len(exposes), required, with_availability=True)
            except ValueError as exc:
                log.warning("%s/bridge/devices: %s ignored: %s", base, fn, exc)
                continue
            if spec is not None:
                out.append(spec)
                members.setdefault(ieee, spec)
    out.extend(_groups(_json(groups, f"{base}/bridge/groups"), base, members))
    return out


def _groups(groups: Any, base: str, members: dict[str, DeviceSpec]) -> list[DeviceSpec]:
    """A group is commanded and reports like one device; it has no availability."""
    out: list[DeviceSpec] = []
    for group in groups if isinstance(groups, list) else []:
        if not isinstance(group, dict) or not group.get("friendly_name"):
            continue
        specs = [members[str(m.get("ieee_address"))] for m in group.get("members", [])
                 if isinstance(m, dict) and str(m.get("ieee_address")) in members]
        if not specs:
            continue
        kind = LIGHT if any(s.kind == LIGHT for s in specs) else SWITCH
        fn = str(group["friendly_name"])
        caps: dict[str, Any] = {"group": True, "members": sorted({s.name for s in specs})}
        if kind == LIGHT:
            lights = [s for s in specs if s.kind == LIGHT]
            caps.update(dimmable=any(s.capabilities.get("dimmable") for s in lights),
                        brightness_scale=254)
        spec = DeviceSpec(kind=kind, uid=f"group:{group.get('id', fn)}", name=fn, protocol="zigbee2mqtt",
                          command_topic=f"{base}/{fn}/set", schema="json",
                          state_fields={f"{base}/{fn}": (StateField("*", json_object=True),)},
                          capabilities=caps, source_topic=f"{base}/bridge")
        try:
            check_topics(spec)
        except ValueError as exc:
            log.warning("%s/bridge/groups: %s ignored: %s", base, fn, exc)
            continue
        out.append(spec)
    return out
