"""``[settings.mqtt]``: where the broker is and how to talk to devices."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Mapping, Optional
from urllib.parse import unquote, urlsplit

from pydantic import BaseModel, ConfigDict, Field, field_validator

SETTINGS_KEY = "mqtt"
_SCHEMES = {"mqtt": (False, 1883), "tcp": (False, 1883), "mqtts": (True, 8883), "ssl": (True, 8883)}


class MqttSettings(BaseModel):
    """Broker and device-convention settings, read from ``[settings.mqtt]``.

    ``url`` unset means: start the embedded broker (``pip install
    'omniact-iot-mqtt[embedded]'``) on ``127.0.0.1:embedded_port``.
    """

    model_config = ConfigDict(extra="forbid")

    url: Optional[str] = Field(default=None, description="mqtt://host:port or mqtts://host:port")
    username: Optional[str] = None
    password: Optional[str] = None
    password_env: Optional[str] = Field(default=None, description="environment variable holding the password")
    ca_file: Optional[str] = Field(default=None, description="CA bundle for mqtts:// (system CAs if unset)")
    cert_file: Optional[str] = None
    key_file: Optional[str] = None
    tls_insecure: bool = Field(default=False, description="skip host name check (self-signed test brokers)")
    client_id: str = Field(default="", description="empty: a random id per process")
    keepalive: int = Field(default=30, ge=5, le=3600)
    discovery_prefix: str = Field(default="homeassistant", min_length=1)
    zigbee2mqtt_base_topic: Optional[str] = Field(default="zigbee2mqtt", description="None disables Zigbee2MQTT")
    tasmota_discovery_prefix: Optional[str] = Field(
        default="tasmota/discovery", description="Tasmota's native discovery topic prefix; None disables Tasmota")
    birth_message: bool = Field(
        default=True,
        description="publish Home Assistant's birth message (<discovery_prefix>/status 'online') on every connect, "
        "so that devices which announce only on it (not retained) are found")
    state_refresh_after: float = Field(
        default=60.0, ge=0, le=86400,
        description="before a relative command (toggle, brighten, dim), ask a device that can be asked "
        "(Zigbee2MQTT /get, Tasmota STATE) for its state when none came or the last is older than this (seconds)")
    command_qos: int = Field(
        default=0, ge=0, le=2,
        description="QoS of commands; success is judged by the state echo, not by the broker's PUBACK",
    )
    command_timeout: float = Field(default=3.0, gt=0, le=60, description="seconds to wait for the state echo")
    connect_timeout: float = Field(default=3.0, gt=0, le=60)
    mismatch_grace: float = Field(
        default=0.3, ge=0, le=5,
        description="after a non-matching echo, how long to wait for the requested state before MISMATCH",
    )
    reconnect_min_delay: float = Field(default=0.2, gt=0, le=60)
    reconnect_max_delay: float = Field(default=5.0, gt=0, le=600)
    default_light: Optional[str] = Field(default=None, description="light used when a call names none")
    air_conditioner: Optional[str] = Field(default=None, description="which climate device control_AC drives")
    audio_player: Optional[str] = Field(default=None, description="which audio player play_audio drives")
    embedded_port: int = Field(default=1883, ge=0, le=65535, description="port of the embedded broker (0: any)")
    simulate_devices: bool = Field(
        default=False,
        description="start the simulated default home (lights, AC, audio, mode controller, water heater) on the "
        "broker when the deployment starts: for demos and tests, never on a real installation",
    )

    @field_validator("url")
    @classmethod
    def _check_url(cls, value: Optional[str]) -> Optional[str]:
        if value is not None:
            parse_url(value)
        return value

    def resolved_password(self) -> Optional[str]:
        if self.password_env:
            value = os.environ.get(self.password_env)
            if value is None:
                raise ValueError(
                    f"settings.mqtt.password_env: environment variable {self.password_env!r} is not set"
                )
            return value
        return self.password


@dataclass(frozen=True)
class BrokerAddress:
    host: str
    port: int
    tls: bool
    username: Optional[str] = None
    password: Optional[str] = None

    @property
    def url(self) -> str:
        return f"{'mqtts' if self.tls else 'mqtt'}://{self.host}:{self.port}"


def parse_url(url: str) -> BrokerAddress:
    """``mqtt://[user[:pass]@]host[:port]`` (``mqtts://`` for TLS)."""
    parts = urlsplit(url)
    if parts.scheme not in _SCHEMES:
        raise ValueError(f"broker url {url!r}: scheme must be mqtt:// or mqtts://")
    if not parts.hostname:
        raise ValueError(f"broker url {url!r} has no host (expected mqtt://host:port)")
    tls, default_port = _SCHEMES[parts.scheme]
    try:
        port = parts.port or default_port
    except ValueError:
        raise ValueError(f"broker url {url!r}: port is not a number") from None
    return BrokerAddress(
        host=parts.hostname,
        port=port,
        tls=tls,
        username=unquote(parts.username) if parts.username else None,
        password=unquote(parts.password) if parts.password else None,
    )


def load_settings(settings: Mapping[str, Any]) -> MqttSettings:
    """Validate ``[settings.mqtt]`` from a deployment's settings table."""
    from omniact_sdk.config import section

    return section(settings, SETTINGS_KEY, MqttSettings)
