"""One paho-mqtt connection that survives broker restarts.

The network loop runs in paho's background thread and reconnects with
exponential backoff; every subscription is remembered and renewed on each
(re)connect, because a broker that restarted has forgotten them.
"""

from __future__ import annotations

import logging
import threading
import uuid
from typing import Any, Callable, Optional

from .settings import BrokerAddress

log = logging.getLogger("omniact.iot_mqtt.client")

MessageHandler = Callable[[str, bytes], None]


def no_delay(_client: Any, _userdata: Any, sock: Any) -> None:
    """paho's ``on_socket_open``: turn Nagle off. Commands and their echoes are
    tiny packets; with Nagle and delayed ACKs each round trip costs ~40 ms."""
    import socket

    try:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    except (OSError, AttributeError):  # not a TCP socket (websockets, unix)
        pass


def paho() -> Any:
    """paho-mqtt's client module, imported on first use (it is a dependency)."""
    try:
        import paho.mqtt.client as mqtt
    except ImportError as exc:
        raise ImportError("paho-mqtt>=2 is missing; reinstall with: pip install omniact-iot-mqtt") from exc
    return mqtt


class MqttConnection:
    """A reconnecting MQTT client with remembered subscriptions and a sync barrier."""

    def __init__(
        self,
        address: BrokerAddress,
        *,
        client_id: str = "",
        keepalive: int = 30,
        ca_file: Optional[str] = None,
        cert_file: Optional[str] = None,
        key_file: Optional[str] = None,
        tls_insecure: bool = False,
        reconnect_min_delay: float = 0.2,
        reconnect_max_delay: float = 5.0,
        on_change: Optional[Callable[[], None]] = None,
        birth: Optional[tuple[str, str]] = None,
    ) -> None:
        mqtt = paho()
        self.address = address
        self.client_id = client_id or f"omniact-{uuid.uuid4().hex[:12]}"
        self._connected = threading.Event()
        self._lock = threading.Lock()
        self._subs: dict[str, int] = {}
        self._barriers: dict[str, threading.Event] = {}
        self._sync_topic = f"omniact/_sync/{self.client_id}"
        self._on_change = on_change  # told about every connect and disconnect
        self._birth = birth  # (topic, payload) published after every (re)connect
        self.last_error: str = "not connected yet"
        self.connects = 0
        self._closed = False

        client = mqtt.Client(
            callback_api_version=mqtt.CallbackAPIVersion.VERSION2,
            client_id=self.client_id,
            protocol=mqtt.MQTTv311,
        )
        if address.username is not None:
            client.username_pw_set(address.username, address.password)
        if address.tls:
            client.tls_set(ca_certs=ca_file, certfile=cert_file, keyfile=key_file)
            client.tls_insecure_set(tls_insecure)
        client.reconnect_delay_set(min_delay=reconnect_min_delay, max_delay=reconnect_max_delay)  # type: ignore[arg-type]
        client.on_socket_open = no_delay
        client.on_connect = self._handle_connect
        client.on_disconnect = self._handle_disconnect
        client.on_connect_fail = self._handle_connect_fail
        client.message_callback_add(self._sync_topic, self._handle_sync)
        self._client = client
        self._keepalive = keepalive

    # -- lifecycle ---------------------------------------------------------
    def start(self) -> None:
        """Begin connecting in the background; never blocks on the network."""
        self._client.connect_async(self.address.host, self.address.port, keepalive=self._keepalive)
        self._client.loop_start()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._client.disconnect()
        finally:
            self._client.loop_stop()
            self._connected.clear()

    @property
    def connected(self) -> bool:
        return self._connected.is_set()

    def wait_connected(self, timeout: float) -> bool:
        return self._connected.wait(max(0.0, timeout))

    # -- pub/sub -----------------------------------------------------------
    def subscribe(self, topic_filter: str, handler: MessageHandler, qos: int = 1) -> None:
        """Route messages matching ``topic_filter`` to ``handler(topic, payload)``;
        kept across reconnects."""

        def callback(_client: Any, _userdata: Any, msg: Any) -> None:
            try:
                handler(msg.topic, msg.payload)
            except Exception:  # one bad payload must not kill the network thread
                log.exception("handler for %s failed", msg.topic)

        with self._lock:
            if topic_filter in self._subs:
                return
            self._subs[topic_filter] = qos
        self._client.message_callback_add(topic_filter, callback)
        if self.connected:
            self._client.subscribe(topic_filter, qos)

    def publish(self, topic: str, payload: str | bytes, *, qos: int = 1, retain: bool = False) -> bool:
        """Queue a message; False if the client is not connected (nothing sent)."""
        if not self.connected:
            return False
        info = self._client.publish(topic, payload, qos=qos, retain=retain)
        return info.rc == 0

    def barrier(self, timeout: float) -> bool:
        """Wait until every message the broker queued for us before now has been
        handled: we publish to our own sync topic and wait for it to come back
        (the broker keeps per-client order, retained messages included)."""
        nonce = uuid.uuid4().hex
        event = threading.Event()
        with self._lock:
            self._barriers[nonce] = event
        try:
            if not self.publish(self._sync_topic, nonce, qos=1):
                return False
            return event.wait(max(0.0, timeout))
        finally:
            with self._lock:
                self._barriers.pop(nonce, None)

    # -- paho callbacks (network thread) ------------------------------------
    def _handle_connect(self, client: Any, _userdata: Any, _flags: Any, reason_code: Any, _props: Any) -> None:
        if reason_code.is_failure:
            self.last_error = f"broker {self.address.url} refused the connection: {reason_code}"
            log.warning(self.last_error)
            return
        with self._lock:
            subs = [(self._sync_topic, 1), *self._subs.items()]
        client.subscribe(subs)
        if self._birth is not None:  # after subscribing: the answers (re-announcements) must reach us
            client.publish(self._birth[0], self._birth[1], qos=1, retain=False)
        self.connects += 1
        self.last_error = ""
        self._connected.set()
        log.info("connected to %s (connect #%d)", self.address.url, self.connects)
        if self._on_change is not None:
            self._on_change()

    def _handle_disconnect(self, _client: Any, _userdata: Any, _flags: Any, reason_code: Any, _props: Any) -> None:
        was_connected = self._connected.is_set()
        self._connected.clear()
        if was_connected and not self._closed:  # else keep the refusal reason
            self.last_error = f"lost the connection to broker {self.address.url} ({reason_code}); reconnecting"
            log.warning(self.last_error)
        if self._on_change is not None:
            self._on_change()

    def _handle_connect_fail(self, _client: Any, _userdata: Any) -> None:
        self.last_error = f"cannot reach the MQTT broker at {self.address.url}; is it running?"

    def _handle_sync(self, _client: Any, _userdata: Any, msg: Any) -> None:
        with self._lock:
            event = self._barriers.get(msg.payload.decode("ascii", "replace"))
        if event is not None:
            event.set()
