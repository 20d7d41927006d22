"""The shared MQTT hub of one deployment: one connection, the device
directory it fills from discovery, and command verification by state echo."""

from __future__ import annotations

import json
import logging
import threading
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Optional

from omniact_sdk.actions import ResultCode
from omniact_sdk.call_scope import check_may_act

from .client import MqttConnection
from .devices import DeviceSpec
from .directory import DeviceDirectory
from .discovery import parse_homeassistant
from .tasmota import from_tasmota, parse_tasmota_topic
from .zigbee2mqtt import from_zigbee2mqtt
from .settings import BrokerAddress, MqttSettings, load_settings, parse_url

if TYPE_CHECKING:
    from omniact_sdk.skills import CancelToken, SkillContext

    from .embedded import EmbeddedBroker

log = logging.getLogger("omniact.iot_mqtt.hub")

RESOURCE_KEY = "iot_mqtt.client"
UNKNOWN_AVAILABILITY_WAIT = 1.0  # seconds
STATE_REQUEST_WAIT = 1.0  # seconds to wait for the answer to a /get (STATE) request


@dataclass
class CommandOutcome:
    """How one verified command ended; ``observed`` is the device's last state."""

    code: ResultCode
    message: str
    observed: dict[str, Any] = field(default_factory=dict)
    elapsed_s: float = 0.0
    echoes: int = 0  # state messages received after the command


class MqttHub:
    """Connection + discovered devices. Create with :meth:`from_settings` or
    :meth:`from_context`; thread-safe."""

    def __init__(self, settings: MqttSettings) -> None:
        self.settings = settings
        self.directory = DeviceDirectory()
        self._routes: dict[str, set[str]] = {}  # state/availability topic -> device uids
        self._routes_lock = threading.Lock()
        self._sync_lock = threading.Lock()
        self._synced_connect = -1
        self._synced_at = 0.0
        self.embedded: Optional["EmbeddedBroker"] = None
        self.rejected: dict[str, str] = {}  # discovery topic -> why it was not usable
        self._z2m: dict[str, bytes] = {}  # bridge/devices, bridge/groups, bridge/info payloads
        self._conflicts_logged: set[str] = set()
        self._conn: Optional[MqttConnection] = None
        self.error: str = ""

    # -- construction --------------------------------------------------------
    @classmethod
    def from_settings(cls, settings: MqttSettings) -> "MqttHub":
        return cls(settings).start()

    @classmethod
    def from_context(cls, ctx: "SkillContext") -> "MqttHub":
        """The deployment's hub (created and started on first use)."""
        return ctx.resource(RESOURCE_KEY, lambda: cls.from_settings(load_settings(ctx.settings)))

    def _address(self) -> BrokerAddress:
        s = self.settings
        if s.url is None:
            from .embedded import EmbeddedBroker

            self.embedded = EmbeddedBroker(port=s.embedded_port).start()
            url = self.embedded.url
        else:
            url = s.url
        addr = parse_url(url)
        username = s.username if s.username is not None else addr.username
        password = s.resolved_password() if (s.password is not None or s.password_env) else addr.password
        return BrokerAddress(addr.host, addr.port, addr.tls, username, password)

    def start(self) -> "MqttHub":
        """Start connecting in the background. Configuration problems are kept
        in :attr:`error` and reported by every command, never raised here."""
        s = self.settings
        try:
            address = self._address()
            conn = MqttConnection(
                address, client_id=s.client_id, keepalive=s.keepalive, ca_file=s.ca_file,
                cert_file=s.cert_file, key_file=s.key_file, tls_insecure=s.tls_insecure,
                reconnect_min_delay=s.reconnect_min_delay, reconnect_max_delay=s.reconnect_max_delay,
                on_change=self.directory.poke,
                birth=(f"{s.discovery_prefix}/status", "online") if s.birth_message else None,
            )
        except Exception as exc:  # missing extra, bad TLS file, unset password variable
            self.error = f"MQTT not usable: {exc}"
            log.error(self.error)
            return self
        conn.subscribe(f"{s.discovery_prefix}/status", self._on_birth)
        conn.subscribe(f"{s.discovery_prefix}/+/+/config", self._on_config)
        conn.subscribe(f"{s.discovery_prefix}/+/+/+/config", self._on_config)
        if s.zigbee2mqtt_base_topic:
            for part in ("devices", "groups", "info"):
                conn.subscribe(f"{s.zigbee2mqtt_base_topic}/bridge/{part}", self._on_z2m_bridge)
        if s.tasmota_discovery_prefix:
            conn.subscribe(f"{s.tasmota_discovery_prefix}/+/config", self._on_tasmota)
        self._conn = conn
        conn.start()
        return self

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()
        if self.embedded is not None:
            self.embedded.stop()
            self.embedded = None

    @property
    def url(self) -> str:
        return self._conn.address.url if self._conn else (self.settings.url or "")

    @property
    def connected(self) -> bool:
        return self._conn is not None and self._conn.connected

    def last_error(self) -> str:
        if self.error:
            return self.error
        return self._conn.last_error if self._conn else "not started"

    # -- readiness -------------------------------------------------------------
    def ready(self, timeout: float) -> Optional[str]:
        """Wait until connected and discovery is in; None, or why not."""
        if self._conn is None:
            return self.last_error()
        deadline = time.monotonic() + timeout
        if not self._conn.wait_connected(timeout):
            return self.last_error() or f"not connected to {self.url}"
        with self._sync_lock:
            connect_no = self._conn.connects
            if self._synced_connect != connect_no:
                # Two rounds: retained configs first, then the retained state and
                # availability of the devices those configs subscribed us to.
                for _ in range(2):
                    if not self._conn.barrier(deadline - time.monotonic()):
                        return self.last_error() or "broker did not answer in time"
                self._synced_connect = connect_no
                self._synced_at = time.monotonic()
        return None

    def health(self, timeout: float) -> Optional[str]:
        """None if the broker answers a round trip now, else why not. Unlike
        :meth:`ready`, this asks every time: a frozen broker keeps the TCP
        connection open (``connected`` stays true) but answers nothing.
        ``omniact serve``'s readiness calls it (a resource's ``health``)."""
        if self._conn is None:
            return self.last_error()
        if not self._conn.connected:
            return self.last_error() or f"not connected to {self.url}"
        if not self._conn.barrier(timeout):
            return f"broker {self.url} did not answer a round trip within {timeout:g} s"
        return None

    def device_report(self) -> list[dict[str, Any]]:
        """Every discovered device with its availability and last known state
        (``omniact serve``'s ``/v1/devices``)."""
        out = []
        for spec in self.directory.devices():
            state, _ = self.directory.snapshot(spec.uid)
            out.append({"name": spec.name, "kind": spec.kind, "protocol": spec.protocol,
                        "available": self.directory.is_available(spec), "state": state})
        return out

    def settling(self, window: float = 2.0) -> bool:
        """True shortly after a (re)connect, while late announcements may still come."""
        return time.monotonic() - self._synced_at < window

    def devices(self, kind: Optional[str] = None) -> list[DeviceSpec]:
        return self.directory.devices(kind)

    # -- discovery handlers (network thread) -----------------------------------
    def _reject(self, topic: str, reason: str) -> None:
        """Keep why an announcement was not usable; log it once per topic and reason."""
        if self.rejected.get(topic) != reason:
            log.warning("ignored %s", reason)
        self.rejected[topic] = reason

    def _on_birth(self, topic: str, payload: bytes) -> None:
        """Home Assistant's birth message (ours or a Home Assistant's on the same
        broker): devices answer it by announcing again, not always retained, so
        the next little while counts as settling (unknown names are retried)."""
        if payload.strip() == b"online":
            self._synced_at = time.monotonic()

    def _on_config(self, topic: str, payload: bytes) -> None:
        if not payload:
            self.rejected.pop(topic, None)
            self.directory.remove_source(topic)
            return
        specs, problems = parse_homeassistant(topic, payload, self.settings.discovery_prefix)
        if problems:
            self._reject(topic, "; ".join(problems))
        else:
            self.rejected.pop(topic, None)
        self._replace(topic, specs)  # a config that changed into something unusable keeps nothing

    def _on_tasmota(self, topic: str, payload: bytes) -> None:
        prefix = self.settings.tasmota_discovery_prefix or "tasmota/discovery"
        if not parse_tasmota_topic(topic, prefix):
            return
        if not payload:
            self.directory.remove_source(topic)
            return
        try:
            specs = from_tasmota(topic, payload)
            self.rejected.pop(topic, None)
        except ValueError as exc:
            self._reject(topic, str(exc))
            specs = []
        self._replace(topic, specs)

    def _on_z2m_bridge(self, topic: str, payload: bytes) -> None:
        base = self.settings.zigbee2mqtt_base_topic or "zigbee2mqtt"
        self._z2m[topic.rsplit("/", 1)[-1]] = payload
        info = None
        if self._z2m.get("info"):
            try:
                info = json.loads(self._z2m["info"])
            except ValueError:
                self._reject(topic, f"{base}/bridge/info is not JSON")
        specs = from_zigbee2mqtt(self._z2m.get("devices", b""), base, info=info, groups=self._z2m.get("groups", b""))
        self._replace(f"{base}/bridge", specs)

    def _replace(self, source: str, specs: list[DeviceSpec]) -> None:
        """The devices announced on ``source`` are now exactly ``specs``."""
        kept = tuple(s.uid for s in specs if self._add(s))
        self.directory.remove_source(source, keep=kept)
        for key, clash in self.directory.conflicts().items():
            if key not in self._conflicts_logged:
                self._conflicts_logged.add(key)
                log.warning("name conflict: %s", "; ".join(f"{s.name!r} id {s.uid!r} from {s.source_topic}"
                                                           for s in clash))

    def _add(self, spec: DeviceSpec) -> bool:
        if not self.directory.upsert(spec):
            return False
        assert self._conn is not None
        for topic in spec.subscribe_topics():
            with self._routes_lock:
                self._routes.setdefault(topic, set()).add(spec.uid)
            self._conn.subscribe(topic, self._on_device_message)
        return True

    def _on_device_message(self, topic: str, payload: bytes) -> None:
        with self._routes_lock:
            uids = list(self._routes.get(topic, ()))
        by_uid = {s.uid: s for s in self.directory.devices()}
        for uid in uids:
            spec = by_uid.get(uid)
            if spec is None:
                continue
            for avail in spec.availability:
                if avail.topic == topic:
                    online = avail.parse(payload)
                    if online is not None:
                        self.directory.on_availability(uid, topic, online)
            if topic in spec.state_fields:
                values = spec.read(topic, payload)
                if values:
                    self.directory.on_state(uid, values, confirming=spec.confirms(topic))

    def current_state(self, spec: DeviceSpec, timeout: float) -> dict[str, Any]:
        """The device's state, asked for first (Zigbee2MQTT ``/get``, Tasmota
        ``STATE``) when none has come or it is older than ``state_refresh_after``:
        Zigbee2MQTT does not retain state, so a relative command would otherwise
        start from nothing."""
        directory = self.directory
        age = directory.state_age(spec.uid)
        fresh = age is not None and age <= self.settings.state_refresh_after
        if spec.get_request is None or fresh or self._conn is None or not self.connected:
            return directory.snapshot(spec.uid)[0]
        before = directory.updated_at(spec.uid)
        topic, payload = spec.get_request
        if self._conn.publish(topic, payload, qos=self.settings.command_qos):
            directory.wait(lambda: directory.updated_at(spec.uid) != before, min(timeout, STATE_REQUEST_WAIT))
        return directory.snapshot(spec.uid)[0]

    # -- commands ----------------------------------------------------------------
    def execute(
        self,
        spec: DeviceSpec,
        publishes: list[tuple[str, Any]],
        matches: Callable[[dict[str, Any]], bool],
        *,
        timeout: float,
        cancel: Optional["CancelToken"] = None,
    ) -> CommandOutcome:
        """Publish the command and wait for the device to report the requested
        state. Returns within ``timeout`` (plus a few milliseconds) whatever happens."""
        start = time.monotonic()
        deadline = start + timeout
        grace = self.settings.mismatch_grace
        directory = self.directory

        def done(code: ResultCode, message: str, seq0: int = 0) -> CommandOutcome:
            values, seq = directory.snapshot(spec.uid)
            return CommandOutcome(code, message, values, time.monotonic() - start, max(0, seq - seq0))

        if not self.connected:
            return done(ResultCode.UNAVAILABLE, f"MQTT broker unavailable: {self.last_error()}")
        if not directory.availability_known(spec):
            # Retained availability can trail the discovery sync on some brokers (amqtt).
            directory.wait(lambda: directory.availability_known(spec), min(timeout, UNKNOWN_AVAILABILITY_WAIT))
        if not directory.is_available(spec):
            why = "its availability topic says so" if directory.availability_known(spec) else "no availability report"
            return done(ResultCode.UNAVAILABLE, f"{spec.name} is offline ({why})")
        _, seq0 = directory.snapshot(spec.uid)
        assert self._conn is not None
        # A thread left behind by a call the executor already reported (timed out, cancelled)
        # sends nothing: a retry must not find the command done twice.
        check_may_act(f"{spec.name}: MQTT command")
        for topic, payload in publishes:
            data = payload if isinstance(payload, (str, bytes)) else json.dumps(payload)
            try:
                sent = self._conn.publish(topic, data, qos=self.settings.command_qos)
            except ValueError as exc:  # paho refuses the topic; discovery checks make this a last line
                return done(ResultCode.REJECTED, f"cannot send to {topic!r}: {exc}", seq0)
            if not sent:
                return done(ResultCode.UNAVAILABLE, f"could not publish to {topic}: {self.last_error()}", seq0)

        seen = seq0
        mismatch_until: Optional[float] = None
        while True:
            def changed() -> bool:
                return (directory.snapshot(spec.uid)[1] != seen or not self.connected
                        or not directory.is_available(spec))

            now = time.monotonic()
            limit = min(deadline, mismatch_until or deadline) - now
            directory.wait(changed, min(0.05, max(0.0, limit)))  # short slices: cancel is polled
            now = time.monotonic()
            values, seen = directory.snapshot(spec.uid)
            if seen != seq0 and matches(values):
                return done(ResultCode.OK, f"{spec.name} confirmed the new state", seq0)
            if cancel is not None and cancel.cancelled:
                return done(ResultCode.CANCELLED, f"cancelled: {cancel.reason}", seq0)
            if not self.connected:
                return done(ResultCode.UNAVAILABLE,
                            f"lost the MQTT broker while waiting for {spec.name}: {self.last_error()}", seq0)
            if not directory.is_available(spec):
                return done(ResultCode.UNAVAILABLE, f"{spec.name} went offline before confirming", seq0)
            if seen != seq0 and mismatch_until is None:
                mismatch_until = min(deadline, now + grace)
            if mismatch_until is not None and now >= mismatch_until:
                return done(ResultCode.MISMATCH,
                            f"{spec.name} reported a state other than the one requested", seq0)
            if now >= deadline:
                return done(ResultCode.TIMEOUT,
                            f"{spec.name} did not confirm within {timeout:.1f} s (no state echo)", seq0)
