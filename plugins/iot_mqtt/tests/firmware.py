"""Device firmware on bare paho clients, for the published fixtures: each class
answers on the wire the way the real firmware does (no plugin code involved),
so a fixture's announcement is driven end to end through a real Mosquitto.

Fixture topics are rewritten per test (``homeassistant`` -> the test's
discovery prefix, ``zigbee2mqtt`` -> its base, ``tasmota/discovery`` -> its
Tasmota prefix), so that tests sharing one broker never see each other."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any, Callable, Optional

from omniact_iot_mqtt.client import paho
from omniact_iot_mqtt.colour import to_xy
from omniact_iot_mqtt.settings import parse_url

FIXTURES = Path(__file__).parent / "fixtures"


def tasmota_prefix(topics: dict[str, str]) -> str:
    """The per-test Tasmota discovery prefix that goes with a test's ``topics``."""
    return topics.get("tasmota_discovery_prefix") or topics["discovery_prefix"].replace("ha_", "tasmota_", 1) + "/discovery"


def load_fixture(name: str, topics: dict[str, str]) -> dict[str, Any]:
    text = (FIXTURES / name).read_text()
    text = text.replace('"homeassistant/', f'"{topics["discovery_prefix"]}/')
    text = text.replace('"tasmota/discovery/', f'"{tasmota_prefix(topics)}/')
    return json.loads(text)


class Firmware:
    """One device's MQTT connection: subscriptions with handlers, publishes,
    the commands it received, and ``ignore`` (the next N commands get no answer)."""

    def __init__(self, url: str, *, will: Optional[tuple[str, str]] = None) -> None:
        mqtt = paho()
        addr = parse_url(url)
        self.client = mqtt.Client(callback_api_version=mqtt.CallbackAPIVersion.VERSION2)
        if will:
            self.client.will_set(will[0], will[1], qos=1, retain=True)
        self.commands: list[tuple[str, str]] = []
        self.ignore = 0
        self.retained: list[str] = []  # cleared on close
        self._lock = threading.Lock()
        self.client.connect(addr.host, addr.port)
        self.client.loop_start()

    def on(self, topic_filter: str, handler: Callable[[str, str], None]) -> None:
        def callback(_c: Any, _u: Any, msg: Any) -> None:
            payload = msg.payload.decode("utf-8", "replace")
            with self._lock:
                self.commands.append((msg.topic, payload))
                if self.ignore > 0:
                    self.ignore -= 1
                    return
                handler(msg.topic, payload)

        self.client.message_callback_add(topic_filter, callback)
        self.client.subscribe(topic_filter, 1)

    def publish(self, topic: str, payload: Any, *, retain: bool = False, wait: bool = False) -> None:
        data = payload if isinstance(payload, (str, bytes)) else json.dumps(payload)
        info = self.client.publish(topic, data, qos=1, retain=retain)
        if retain and topic not in self.retained:
            self.retained.append(topic)
        if wait:
            info.wait_for_publish(3)

    def sync(self) -> None:
        """Wait until the broker has our subscriptions and earlier publishes."""
        self.publish("omniact/_firmware_sync", "x", wait=True)

    def close(self) -> None:
        for topic in self.retained:
            self.client.publish(topic, b"", qos=1, retain=True).wait_for_publish(3)
        self.client.disconnect()
        self.client.loop_stop()


def announce(fw: Firmware, fixture: dict[str, Any]) -> None:
    for cfg in fixture["configs"]:
        fw.publish(cfg["topic"], cfg["payload"], retain=True)


class HaSwitch:
    """A switch that echoes ``payload_on``/``payload_off`` on its state topic."""

    def __init__(self, fw: Firmware, cfg: dict[str, Any]) -> None:
        base = cfg.get("~", "")
        cmd = (cfg.get("command_topic") or cfg["cmd_t"]).replace("~", base)
        self.state_topic = (cfg.get("state_topic") or cfg["stat_t"]).replace("~", base)
        self.state = "OFF"
        fw.on(cmd, self._set)
        self.fw = fw

    def _set(self, _topic: str, payload: str) -> None:
        if payload in ("ON", "OFF"):
            self.state = payload
            self.fw.publish(self.state_topic, payload)


class OfficeRgbLight:
    """The default-schema light of the Office RGB example: one topic per attribute,
    JSON on the state topics (the templates read ``value_json.*``)."""

    def __init__(self, fw: Firmware, cfg: dict[str, Any]) -> None:
        self.fw, self.cfg = fw, cfg
        self.state = {"state": "OFF", "brightness": 255, "rgb": [255, 255, 255]}
        fw.on(cfg["command_topic"], self._switch)
        fw.on(cfg["brightness_command_topic"], self._brightness)
        fw.on(cfg["rgb_command_topic"], self._rgb)

    def _switch(self, _t: str, payload: str) -> None:
        if payload in ("ON", "OFF"):
            self.state["state"] = payload
            self.fw.publish(self.cfg["state_topic"], {"state": payload})

    def _brightness(self, _t: str, payload: str) -> None:
        self.state["brightness"] = int(float(payload))
        self.fw.publish(self.cfg["brightness_state_topic"], {"brightness": self.state["brightness"]})

    def _rgb(self, _t: str, payload: str) -> None:
        self.state["rgb"] = [int(c) for c in payload.split(",")]
        self.fw.publish(self.cfg["rgb_state_topic"], {"rgb": self.state["rgb"]})


class ShellyBulb:
    """A Shelly bulb in white mode: ``{"turn", "brightness" 0-100, "temp" K}`` in,
    ``{"ison", "mode", "brightness", "temp"}`` out; "true"/"false" availability."""

    def __init__(self, fw: Firmware, cfg: dict[str, Any]) -> None:
        self.fw, self.cfg = fw, cfg
        self.status = {"ison": False, "mode": "white", "brightness": 100, "temp": 4000}
        fw.publish(cfg["availability_topic"], "true", retain=True)
        fw.on(cfg["command_topic"], self._set)

    def _set(self, _t: str, payload: str) -> None:
        cmd = json.loads(payload)
        self.status["ison"] = cmd.get("turn") == "on"
        for key in ("brightness", "temp"):
            if key in cmd:
                self.status[key] = int(cmd[key])
        self.fw.publish(self.cfg["state_topic"], self.status)


class JsonLight:
    """A JSON-schema light (also Zigbee2MQTT's device side): merge and echo."""

    def __init__(self, fw: Firmware, command_topic: str, state_topic: str, state: Optional[dict[str, Any]] = None,
                 retain: bool = True) -> None:
        self.fw, self.state_topic, self.retain = fw, state_topic, retain
        self.state = state or {"state": "OFF", "brightness": 0}
        fw.on(command_topic, self._set)

    def _set(self, _t: str, payload: str) -> None:
        self.state.update(json.loads(payload))
        self.fw.publish(self.state_topic, self.state, retain=self.retain)


class StudyAc:
    """The climate example: power on its own topic, mode "on"/"off" (the
    published mode_command_template), a JSON target temperature."""

    def __init__(self, fw: Firmware, cfg: dict[str, Any]) -> None:
        self.fw, self.cfg = fw, cfg
        self.power, self.state = "OFF", {"mode": "off", "target": 24, "fan": "low"}
        fw.on(cfg["power_command_topic"], self._power)
        fw.on(cfg["mode_command_topic"], self._mode)
        fw.on(cfg["temperature_command_topic"], self._temp)
        fw.on(cfg["fan_mode_command_topic"], self._fan)

    def _echo(self) -> None:
        self.fw.publish(self.cfg["mode_state_topic"], self.state)

    def _power(self, _t: str, payload: str) -> None:
        self.power = payload

    def _mode(self, _t: str, payload: str) -> None:
        self.state["mode"] = "cool" if payload == "on" and self.power == "ON" else "off"
        self._echo()

    def _temp(self, _t: str, payload: str) -> None:
        self.state["target"] = json.loads(payload)["target"]
        self._echo()

    def _fan(self, _t: str, payload: str) -> None:
        self.state["fan"] = payload
        self._echo()


class Zigbee2Mqtt:
    """The bridge: retained device/group lists and info, state NOT retained
    (Zigbee2MQTT's default), /set and /get per device and group, availability
    only when the info says it is on."""

    def __init__(self, fw: Firmware, base: str, fixture: dict[str, Any], *, info: str = "info_default",
                 offline: tuple[str, ...] = ()) -> None:
        self.fw, self.base = fw, base
        self.devices = {d["friendly_name"]: d for d in fixture["devices"] if d.get("type") != "Coordinator"}
        self.groups = {g["friendly_name"]: g for g in fixture["groups"]}
        self.state: dict[str, dict[str, Any]] = {name: self._initial(d) for name, d in self.devices.items()}
        self.gets: list[str] = []
        info_payload = fixture[info]
        avail = (info_payload.get("config") or {}).get("availability")
        fw.publish(f"{base}/bridge/info", info_payload, retain=True)
        fw.publish(f"{base}/bridge/devices", fixture["devices"], retain=True)
        fw.publish(f"{base}/bridge/groups", fixture["groups"], retain=True)
        if avail:
            for name in self.devices:
                word = "offline" if name in offline else "online"
                fw.publish(f"{base}/{name}/availability", {"state": word}, retain=True)
        for name in [*self.devices, *self.groups]:
            fw.on(f"{base}/{name}/set", self._set)
            fw.on(f"{base}/{name}/get", self._get)

    @staticmethod
    def _initial(dev: dict[str, Any]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for expose in dev["definition"]["exposes"]:
            for f in expose.get("features", []):
                if f["name"] == "state":
                    out[f["property"]] = "OFF"
                elif f["name"] == "brightness":
                    out[f["property"]] = 254
        return out

    def _name(self, topic: str) -> str:
        return topic[len(self.base) + 1:].rsplit("/", 1)[0]

    def _apply(self, name: str, cmd: dict[str, Any]) -> None:
        state = self.state[name]
        for key, value in cmd.items():
            if key == "color":  # the bulb reports the colour it shows as xy
                x, y = to_xy(value) or (0.3, 0.3)
                state["color"], state["color_mode"] = {"x": round(x, 4), "y": round(y, 4)}, "xy"
            elif key == "color_temp":
                state["color_temp"], state["color_mode"] = value, "color_temp"
            else:
                state[key] = value

    def _set(self, topic: str, payload: str) -> None:
        name, cmd = self._name(topic), json.loads(payload)
        if name in self.groups:
            members = {m["ieee_address"] for m in self.groups[name]["members"]}
            for dev_name, dev in self.devices.items():
                if dev["ieee_address"] in members:
                    self._apply(dev_name, cmd)
                    self.fw.publish(f"{self.base}/{dev_name}", self.state[dev_name])
            self.fw.publish(f"{self.base}/{name}", cmd)
            return
        self._apply(name, cmd)
        self.fw.publish(f"{self.base}/{name}", self.state[name])

    def _get(self, topic: str, payload: str) -> None:
        name = self._name(topic)
        self.gets.append(name)
        if name in self.state:
            self.fw.publish(f"{self.base}/{name}", self.state[name])


class Tasmota:
    """Tasmota's command/answer topics for one discovery config: POWER<n>,
    Dimmer, CT, Color and STATE on cmnd/, answers on stat/RESULT and
    stat/POWER<n>, telemetry on tele/STATE, LWT on tele/LWT."""

    def __init__(self, fw: Firmware, cfg: dict[str, Any]) -> None:
        self.fw, self.t = fw, cfg["t"]
        outputs = [i for i, r in enumerate(cfg["rl"]) if r]
        self.keys = ["POWER"] if len(outputs) == 1 else [f"POWER{i + 1}" for i in outputs]
        self.state: dict[str, Any] = {k: "OFF" for k in self.keys}
        if cfg.get("lt_st"):
            self.state.update(Dimmer=100, CT=300, Color="FFFFFF0000")
        fw.publish(f"tele/{self.t}/LWT", cfg.get("onln", "Online"), retain=True)
        fw.on(f"cmnd/{self.t}/+", self._cmnd)

    def _cmnd(self, topic: str, payload: str) -> None:
        cmd = topic.rsplit("/", 1)[-1].upper()
        if cmd == "STATE":
            self.fw.publish(f"stat/{self.t}/RESULT", self.state)
            self.fw.publish(f"tele/{self.t}/STATE", self.state)
            return
        key = next((k for k in self.keys if k.upper() == cmd), None)
        if key is not None:
            if payload.upper() in ("ON", "OFF"):
                self.state[key] = payload.upper()
            elif payload.upper() == "TOGGLE":
                self.state[key] = "OFF" if self.state[key] == "ON" else "ON"
            answer = {key: self.state[key]}
            self.fw.publish(f"stat/{self.t}/RESULT", answer)
            self.fw.publish(f"stat/{self.t}/{key}", self.state[key])
            return
        if cmd == "DIMMER":
            self.state.update(Dimmer=int(payload), POWER="ON")
        elif cmd == "CT":
            self.state.update(CT=int(payload), POWER="ON")
        elif cmd == "COLOR":
            r, g, b = (int(c) for c in payload.split(","))
            self.state.update(Color=f"{r:02X}{g:02X}{b:02X}0000", POWER="ON")
        else:
            return
        self.fw.publish(f"stat/{self.t}/RESULT", {k: v for k, v in self.state.items()})
