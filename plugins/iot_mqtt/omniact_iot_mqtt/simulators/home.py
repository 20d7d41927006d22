"""The simulated household: the paper's default devices on one broker, and the
Zigbee2MQTT bridge's retained device list for the lights that use it."""

from __future__ import annotations

import json
from typing import Iterable, Optional

from ..devices import normalize_name
from .air_conditioner import SimClimate
from .audio_player import SimAudioPlayer
from .device import SimulatedDevice
from .home_mode import SimSelect
from .light import SimLight

__all__ = ["SimulatedHome", "default_devices"]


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
