"""Simulated smart-home devices that speak the same MQTT conventions as real
ones: they announce themselves (Home Assistant discovery or Zigbee2MQTT's
device list), keep and echo their state (retained), publish availability with
a last will, and can be told to ignore or corrupt commands or to drop off the
network.

    with SimulatedHome("mqtt://127.0.0.1:1883") as home:   # default_devices()
        home["living room light"].inject("ignore")          # next command: no echo
        home["entrance light"].go_offline()                  # broker sends its last will

Each device has its own MQTT connection, because a last will belongs to a
connection.
"""

from __future__ import annotations

import json
import logging
import threading
import uuid
from dataclasses import dataclass
from typing import Any, Iterable, Literal, Optional

from .client import no_delay, paho
from .devices import normalize_name
from .settings import parse_url

log = logging.getLogger("omniact.iot_mqtt.sim")

Fault = Literal["ignore", "corrupt"]


def _slug(name: str) -> str:
    return normalize_name(name).replace(" ", "_")


@dataclass
class _Armed:
    fault: Fault
    remaining: Optional[int]  # None: until cleared


class SimulatedDevice:
    """Base: connection, availability, retained state, fault injection."""

    component = ""
    state_qos = 0

    def __init__(self, name: str, *, object_id: Optional[str] = None) -> None:
        self.name = name
        self.object_id = object_id or _slug(name)
        self.state: dict[str, Any] = {}
        self.commands: list[tuple[str, Any]] = []  # what arrived, for tests
        self._faults: list[_Armed] = []
        self._lock = threading.RLock()
        self._client: Any = None
        self._ready = threading.Event()
        self._pending: list[Any] = []
        self.prefix = "homeassistant"
        self.z2m_base = "zigbee2mqtt"
        self.online = False

    # -- topics (subclasses may override) ------------------------------------
    @property
    def base(self) -> str:
        return f"omniact_sim/{self.object_id}"

    @property
    def availability_topic(self) -> str:
        return f"{self.base}/availability"

    @property
    def state_topic(self) -> str:
        return f"{self.base}/state"

    def availability_payload(self, online: bool) -> str:
        return "online" if online else "offline"

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        return []

    def command_topics(self) -> list[str]:
        return [f"{self.base}/set"]

    def state_payload(self) -> str:
        return json.dumps(self.state)

    def apply(self, topic: str, payload: bytes) -> bool:
        """Change ``self.state`` from a command; False when it was not understood."""
        raise NotImplementedError

    def corrupt(self) -> None:
        """Make the reported state differ from what was asked."""
        raise NotImplementedError

    # -- fault injection -------------------------------------------------------
    def inject(self, fault: Fault, times: Optional[int] = 1) -> None:
        """``ignore``: the next ``times`` commands get no reaction and no echo;
        ``corrupt``: they are answered with a state other than the one asked."""
        if fault not in ("ignore", "corrupt"):
            raise ValueError(f"unknown fault {fault!r}; use 'ignore' or 'corrupt'")
        with self._lock:
            self._faults.append(_Armed(fault, times))

    def clear_faults(self) -> None:
        with self._lock:
            self._faults.clear()

    def _take_fault(self) -> Optional[Fault]:
        with self._lock:
            if not self._faults:
                return None
            armed = self._faults[0]
            if armed.remaining is not None:
                armed.remaining -= 1
                if armed.remaining <= 0:
                    self._faults.pop(0)
            return armed.fault

    # -- connection ------------------------------------------------------------
    def connect(self, url: str, *, username: Optional[str] = None, password: Optional[str] = None,
                ca_file: Optional[str] = None) -> None:
        mqtt = paho()
        addr = parse_url(url)
        client = mqtt.Client(callback_api_version=mqtt.CallbackAPIVersion.VERSION2,
                             client_id=f"sim-{self.object_id}-{uuid.uuid4().hex[:6]}", protocol=mqtt.MQTTv311)
        user = username if username is not None else addr.username
        if user is not None:
            client.username_pw_set(user, password if password is not None else addr.password)
        if addr.tls:
            client.tls_set(ca_certs=ca_file)
        client.will_set(self.availability_topic, self.availability_payload(False), qos=1, retain=True)
        client.reconnect_delay_set(0.2, 2.0)
        client.on_socket_open = no_delay
        client.on_connect = self._on_connect
        client.on_message = self._on_message
        self._ready.clear()
        self._client = client
        client.connect_async(addr.host, addr.port, keepalive=30)
        client.loop_start()

    def wait_ready(self, timeout: float) -> bool:
        """Connected and announced (discovery, availability and state acknowledged)."""
        if not self._ready.wait(timeout):
            return False
        for info in list(self._pending):
            info.wait_for_publish(timeout)
        return True

    def _on_connect(self, client: Any, _u: Any, _f: Any, reason_code: Any, _p: Any) -> None:
        if reason_code.is_failure:
            log.warning("simulated %s: broker refused: %s", self.name, reason_code)
            return
        client.subscribe([(t, 1) for t in self.command_topics()])
        pending = [client.publish(topic, json.dumps(cfg), qos=1, retain=True) for topic, cfg in self.discovery()]
        pending.append(client.publish(self.availability_topic, self.availability_payload(True), qos=1, retain=True))
        pending.append(client.publish(self.state_topic, self.state_payload(), qos=1, retain=True))
        self._pending = pending
        self.online = True
        self._ready.set()

    def _on_message(self, client: Any, _u: Any, msg: Any) -> None:
        with self._lock:
            self.commands.append((msg.topic, msg.payload.decode("utf-8", "replace")))
            fault = self._take_fault()
            if fault == "ignore":
                return
            if not self.apply(msg.topic, msg.payload):
                return
            if fault == "corrupt":
                self.corrupt()
            payload = self.state_payload()
        # QoS 0 as Zigbee2MQTT and Tasmota send state; a QoS 1 echo makes the broker
        # PUBACK the device, and Nagle then holds the next command ~40 ms on brokers
        # without set_tcp_nodelay.
        client.publish(self.state_topic, payload, qos=self.state_qos, retain=True)

    def go_offline(self) -> None:
        """Drop off the network without saying goodbye: the broker publishes
        this device's last will (availability offline)."""
        client, self._client = self._client, None
        self.online = False
        if client is None:
            return
        sock = client.socket()
        if sock is not None:  # shut the TCP stream first: the broker sees EOF at once
            import socket

            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        client.loop_stop()  # and no reconnect: _thread_terminate stops paho's retry loop

    def go_online(self, url: str, **kwargs: Any) -> None:
        self.connect(url, **kwargs)

    def disconnect(self, *, remove: bool = False) -> None:
        """Leave cleanly: availability offline (and, with ``remove``, clear the
        retained discovery so the device disappears)."""
        client, self._client = self._client, None
        self.online = False
        if client is None:
            return
        infos = [client.publish(self.availability_topic, self.availability_payload(False), qos=1, retain=True)]
        if remove:
            infos += [client.publish(topic, b"", qos=1, retain=True) for topic, _ in self.discovery()]
            infos.append(client.publish(self.state_topic, b"", qos=1, retain=True))
        for info in infos:
            try:
                info.wait_for_publish(2.0)
            except (RuntimeError, ValueError):
                pass
        client.disconnect()
        client.loop_stop()

    def _device_block(self) -> dict[str, Any]:
        return {"ids": [f"omniact_sim_{self.object_id}"], "name": self.name, "mf": "OmniAct", "mdl": "simulator"}


class SimLight(SimulatedDevice):
    """A dimmable light: Home Assistant JSON schema (abbreviated discovery keys,
    as Tasmota and ESPHome send them) or a Zigbee2MQTT light."""

    component = "light"

    def __init__(self, name: str, *, object_id: Optional[str] = None,
                 protocol: Literal["homeassistant", "zigbee2mqtt"] = "homeassistant",
                 brightness_scale: Optional[int] = None, on: bool = False, brightness_pct: int = 100) -> None:
        super().__init__(name, object_id=object_id)
        self.protocol = protocol
        self.scale = brightness_scale or (254 if protocol == "zigbee2mqtt" else 255)
        self.state = {"state": "ON" if on else "OFF", "brightness": round(brightness_pct * self.scale / 100)}
        if protocol == "homeassistant":
            self.state["color_mode"] = "brightness"

    @property
    def base(self) -> str:
        if self.protocol == "zigbee2mqtt":
            return f"{self.z2m_base}/{self.name}"
        return super().base

    @property
    def state_topic(self) -> str:
        return self.base if self.protocol == "zigbee2mqtt" else super().state_topic

    def availability_payload(self, online: bool) -> str:
        word = "online" if online else "offline"
        return json.dumps({"state": word}) if self.protocol == "zigbee2mqtt" else word

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        if self.protocol == "zigbee2mqtt":
            return []  # announced in the bridge's device list (SimulatedHome)
        return [(f"{self.prefix}/light/{self.object_id}/config", {
            "~": self.base, "name": None, "uniq_id": f"sim_{self.object_id}", "schema": "json",
            "cmd_t": "~/set", "stat_t": "~/state", "avty_t": "~/availability",
            "brightness": True, "bri_scl": self.scale, "sup_clrm": ["brightness"], "dev": self._device_block(),
        })]

    def z2m_entry(self) -> dict[str, Any]:
        return {"friendly_name": self.name, "ieee_address": f"0x{uuid.uuid5(uuid.NAMESPACE_DNS, self.name).hex[:16]}",
                "type": "Router", "supported": True,
                "definition": {"model": "SIM-LIGHT", "vendor": "OmniAct", "exposes": [{
                    "type": "light", "features": [
                        {"type": "binary", "name": "state", "property": "state", "value_on": "ON", "value_off": "OFF"},
                        {"type": "numeric", "name": "brightness", "property": "brightness",
                         "value_min": 0, "value_max": self.scale}]}]}}

    def apply(self, topic: str, payload: bytes) -> bool:
        try:
            cmd = json.loads(payload)
        except ValueError:
            return False
        if not isinstance(cmd, dict):
            return False
        if "brightness" in cmd:
            self.state["brightness"] = max(0, min(self.scale, int(cmd["brightness"])))
        state = str(cmd.get("state", "ON" if "brightness" in cmd else "")).upper()
        if state == "TOGGLE":
            state = "OFF" if self.state["state"] == "ON" else "ON"
        if state in ("ON", "OFF"):
            self.state["state"] = state
            if state == "ON" and not self.state["brightness"]:
                self.state["brightness"] = self.scale
        return True

    def corrupt(self) -> None:
        if self.state["state"] == "OFF":
            self.state["state"] = "ON"
            return
        b = self.state["brightness"]
        self.state["brightness"] = b - self.scale // 3 if b > self.scale // 2 else b + self.scale // 3


class SimClimate(SimulatedDevice):
    """An air conditioner as a Home Assistant ``climate``: one command topic per
    attribute, one JSON state topic read through ``{{ value_json.X }}``."""

    component = "climate"

    def __init__(self, name: str, *, object_id: Optional[str] = None,
                 modes: Iterable[str] = ("off", "cool", "heat", "auto", "dry", "fan_only"),
                 fan_modes: Iterable[str] = ("auto", "low", "medium", "high"),
                 min_temp: float = 16, max_temp: float = 30, temp_step: float = 0.5) -> None:
        super().__init__(name, object_id=object_id)
        self.modes, self.fan_modes = list(modes), list(fan_modes)
        self.min_temp, self.max_temp, self.temp_step = min_temp, max_temp, temp_step
        self.state = {"mode": "off", "temperature": 24.0, "fan_mode": "auto", "current_temperature": 27.0}

    def command_topics(self) -> list[str]:
        return [f"{self.base}/{a}/set" for a in ("mode", "temperature", "fan_mode")]

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        cfg: dict[str, Any] = {"~": self.base, "name": None, "uniq_id": f"sim_{self.object_id}",
                               "avty_t": "~/availability", "dev": self._device_block(),
                               "modes": self.modes, "fan_modes": self.fan_modes, "min_temp": self.min_temp,
                               "max_temp": self.max_temp, "temp_step": self.temp_step, "temperature_unit": "C",
                               "curr_temp_t": "~/state", "curr_temp_tpl": "{{ value_json.current_temperature }}"}
        for attr in ("mode", "temperature", "fan_mode"):
            cfg[f"{attr}_command_topic"] = f"~/{attr}/set"
            cfg[f"{attr}_state_topic"] = "~/state"
            cfg[f"{attr}_state_template"] = "{{ value_json.%s }}" % attr
        return [(f"{self.prefix}/climate/{self.object_id}/config", cfg)]

    def apply(self, topic: str, payload: bytes) -> bool:
        attr = topic[len(self.base) + 1:].split("/")[0]
        text = payload.decode("utf-8", "replace").strip()
        if attr == "mode" and text in self.modes:
            self.state["mode"] = text
        elif attr == "fan_mode" and text in self.fan_modes:
            self.state["fan_mode"] = text
        elif attr == "temperature":
            try:
                value = float(text)
            except ValueError:
                return False
            self.state["temperature"] = max(self.min_temp, min(self.max_temp, value))
        else:
            return False
        return True

    def corrupt(self) -> None:
        t = self.state["temperature"]
        self.state["temperature"] = t - 2 if t + 2 > self.max_temp else t + 2
        others = [m for m in self.modes if m not in (self.state["mode"], "off")]
        if self.state["mode"] != "off" and others:
            self.state["mode"] = others[0]


class SimSelect(SimulatedDevice):
    """A Home Assistant ``select``: raw option strings in and out."""

    component = "select"

    def __init__(self, name: str, options: Iterable[str], *, initial: Optional[str] = None,
                 object_id: Optional[str] = None, entity_name: Optional[str] = None) -> None:
        super().__init__(name, object_id=object_id)
        self.options = list(options)
        self.entity_name = entity_name
        self.state = {"option": initial or self.options[0]}

    def state_payload(self) -> str:
        return str(self.state["option"])

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        return [(f"{self.prefix}/select/{self.object_id}/config", {
            "~": self.base, "name": self.entity_name, "uniq_id": f"sim_{self.object_id}",
            "cmd_t": "~/set", "stat_t": "~/state", "avty_t": "~/availability", "ops": self.options,
            "dev": self._device_block()})]

    def apply(self, topic: str, payload: bytes) -> bool:
        text = payload.decode("utf-8", "replace")
        if text not in self.options:
            return False  # a real select ignores options it does not have
        self.state["option"] = text
        return True

    def corrupt(self) -> None:
        others = [o for o in self.options if o != self.state["option"]]
        self.state["option"] = others[0]


class SimAudioPlayer(SimulatedDevice):
    """An ambient audio player speaking this plugin's ``omniact_json`` media
    player convention (docs/iot_mqtt.md)."""

    component = "media_player"

    def __init__(self, name: str, *, object_id: Optional[str] = None,
                 tracks: Optional[dict[str, list[str]]] = None, volume: int = 30) -> None:
        super().__init__(name, object_id=object_id)
        self.tracks = tracks or {
            "music": ["Morning Jazz", "Piano Classics", "Lo-fi Beats"],
            "white noise": ["Pink Noise", "Fan Hum"],
            "rain": ["Gentle Rain", "Thunderstorm"],
            "nature": ["Forest Birds", "Ocean Waves"],
            "podcast": ["Daily News"],
        }
        self.state = {"state": "stopped", "audio_type": None, "track": None, "volume": volume}

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        return [(f"{self.prefix}/media_player/{self.object_id}/config", {
            "~": self.base, "name": None, "uniq_id": f"sim_{self.object_id}", "schema": "omniact_json",
            "cmd_t": "~/set", "stat_t": "~/state", "avty_t": "~/availability",
            "source_list": list(self.tracks), "tracks": self.tracks, "dev": self._device_block()})]

    def apply(self, topic: str, payload: bytes) -> bool:
        try:
            cmd = json.loads(payload)
        except ValueError:
            return False
        if not isinstance(cmd, dict):
            return False
        action = cmd.get("action", "play")
        if "volume" in cmd:
            self.state["volume"] = max(0, min(100, int(cmd["volume"])))
        if action == "play":
            kind = cmd.get("audio_type") or self.state["audio_type"] or next(iter(self.tracks))
            if kind not in self.tracks:
                return False
            track = cmd.get("track")
            if track is None or track not in self.tracks[kind]:
                track = self.state["track"] if self.state["audio_type"] == kind and self.state["track"] else self.tracks[kind][0]
            self.state.update(state="playing", audio_type=kind, track=track)
        elif action == "resume" and self.state["track"]:
            self.state["state"] = "playing"
        elif action == "pause" and self.state["state"] == "playing":
            self.state["state"] = "paused"
        elif action == "stop":
            self.state["state"] = "stopped"
        elif action != "set_volume":
            return False
        return True

    def corrupt(self) -> None:
        self.state["volume"] = (self.state["volume"] + 37) % 100
        if self.state["state"] == "playing":
            self.state["state"] = "paused"


def default_devices() -> list[SimulatedDevice]:
    """The paper's household: three lights (one on Zigbee2MQTT), an air
    conditioner, an audio player, the home-mode controller and the water heater
    (its target temperature is a ``select`` driven by ``set_home_mode``)."""
    return [
        SimLight("Living Room Light", on=True, brightness_pct=40),
        SimLight("Entrance Light"),
        SimLight("Reading Desk Light", protocol="zigbee2mqtt"),
        SimClimate("Air Conditioner"),
        SimAudioPlayer("Audio Player"),
        SimSelect("Home Mode", ["home", "away", "sleep", "movie", "reading"], initial="home"),
        SimSelect("Water Heater", ["40°C", "45°C", "50°C", "55°C", "60°C", "65°C"], initial="45°C",
                  entity_name="Target Temperature"),
    ]


class SimulatedHome:
    """A set of simulated devices on one broker, plus the Zigbee2MQTT bridge's
    retained device list for those that use Zigbee2MQTT."""

    def __init__(self, url: str, devices: Optional[Iterable[SimulatedDevice]] = None, *,
                 discovery_prefix: str = "homeassistant", zigbee2mqtt_base_topic: str = "zigbee2mqtt",
                 username: Optional[str] = None, password: Optional[str] = None,
                 ca_file: Optional[str] = None) -> None:
        self.url = url
        self.devices = list(default_devices() if devices is None else devices)
        self.prefix, self.z2m_base = discovery_prefix, zigbee2mqtt_base_topic
        self._auth = {"username": username, "password": password, "ca_file": ca_file}
        self._bridge: Optional[SimulatedDevice] = None
        for dev in self.devices:
            dev.prefix, dev.z2m_base = discovery_prefix, zigbee2mqtt_base_topic

    def __getitem__(self, name: str) -> SimulatedDevice:
        want = normalize_name(name)
        for dev in self.devices:
            if want in (normalize_name(dev.name), normalize_name(dev.object_id)):
                return dev
        raise KeyError(f"no simulated device {name!r}; have: {', '.join(d.name for d in self.devices)}")

    def start(self, timeout: float = 5.0) -> "SimulatedHome":
        """Connect every device and wait until all are announced."""
        z2m = [d for d in self.devices if isinstance(d, SimLight) and d.protocol == "zigbee2mqtt"]
        if z2m:
            self._bridge = _Bridge(self.z2m_base, z2m)
        for dev in [*self.devices, *([self._bridge] if self._bridge else [])]:
            dev.connect(self.url, **self._auth)
        for dev in [*self.devices, *([self._bridge] if self._bridge else [])]:
            if not dev.wait_ready(timeout):
                self.stop()
                raise TimeoutError(f"simulated {dev.name} could not connect to {self.url} in {timeout:g} s")
        return self

    def stop(self, *, remove: bool = True) -> None:
        """Disconnect every device; ``remove`` clears their retained announcements."""
        for dev in [*self.devices, *([self._bridge] if self._bridge else [])]:
            dev.disconnect(remove=remove)
        self._bridge = None

    def __enter__(self) -> "SimulatedHome":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


class _Bridge(SimulatedDevice):
    """Zigbee2MQTT's bridge: publishes ``<base>/bridge/devices`` (retained)."""

    def __init__(self, base: str, lights: list[SimLight]) -> None:
        super().__init__("Zigbee2MQTT bridge", object_id="bridge")
        self.z2m_base, self.lights = base, lights

    @property
    def availability_topic(self) -> str:
        return f"{self.z2m_base}/bridge/state"

    @property
    def state_topic(self) -> str:
        return f"{self.z2m_base}/bridge/devices"

    def availability_payload(self, online: bool) -> str:
        return json.dumps({"state": "online" if online else "offline"})

    def command_topics(self) -> list[str]:
        return [f"{self.z2m_base}/bridge/request/#"]

    def state_payload(self) -> str:
        return json.dumps([{"friendly_name": "Coordinator", "type": "Coordinator", "ieee_address": "0x0"},
                           *(light.z2m_entry() for light in self.lights)])

    def apply(self, topic: str, payload: bytes) -> bool:
        return False
