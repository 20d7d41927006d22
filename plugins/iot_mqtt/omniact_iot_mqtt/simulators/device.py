"""The base of every simulated device: its own MQTT connection (a last will
belongs to a connection), availability, retained state and fault injection."""

from __future__ import annotations

import json
import logging
import threading
import uuid
from dataclasses import dataclass
from typing import Any, Literal, Optional

from ..client import no_delay, paho
from ..devices import normalize_name
from ..settings import parse_url

log = logging.getLogger("omniact.iot_mqtt.sim")

Fault = Literal["ignore", "corrupt"]

__all__ = ["Fault", "SimulatedDevice", "slug"]


def slug(name: str) -> str:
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
        self.object_id = object_id or slug(name)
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
