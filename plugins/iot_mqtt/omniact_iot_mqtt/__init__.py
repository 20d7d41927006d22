"""OmniAct skills for smart-home devices on MQTT.

Five entry points in the ``omniact`` group, each contributing one skill:
``iot_mqtt.light`` (``control_light``), ``iot_mqtt.switch`` (``control_switch``,
smart plugs), ``iot_mqtt.air_conditioner`` (``control_air_conditioner``, alias
``control_AC``), ``iot_mqtt.audio_player`` (``play_audio``) and
``iot_mqtt.home_mode`` (``set_home_mode``). They share one MQTT connection per
deployment (``ctx.resource("iot_mqtt.client", ...)``), discover devices from
Home Assistant MQTT discovery, Zigbee2MQTT and Tasmota, and verify every
command by the device's state echo.

Importing this package does no I/O and does not import paho-mqtt.
"""

from __future__ import annotations

__version__ = "0.1.0"
