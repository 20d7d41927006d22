"""Simulated smart-home devices, one module per kind (as ``skills/``), that
speak the same MQTT conventions as real ones: they announce themselves (Home Assistant discovery or Zigbee2MQTT's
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

from .air_conditioner import SimClimate
from .audio_player import SimAudioPlayer
from .device import Fault, SimulatedDevice
from .home import SimulatedHome, default_devices
from .home_mode import SimSelect
from .light import SimLight

__all__ = ["Fault", "SimAudioPlayer", "SimClimate", "SimLight", "SimSelect", "SimulatedDevice", "SimulatedHome",
           "default_devices"]
