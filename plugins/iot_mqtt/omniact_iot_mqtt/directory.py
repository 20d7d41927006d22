"""The devices discovered on the broker and their last reported state.

Written from paho's network thread, read by skills in worker threads; a
condition variable wakes a waiting command whenever a state or availability
message arrives, or the connection drops.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

from .devices import DeviceSpec, normalize_name


class UnknownDevice(LookupError):
    def __init__(self, kind: str, name: str, known: list[str]) -> None:
        self.kind, self.name, self.known = kind, name, known
        listed = ", ".join(known) if known else "none discovered yet (are the devices online and announcing?)"
        what = {"audio": "audio player", "select": "mode controller", "climate": "climate device"}.get(kind, kind)
        super().__init__(f"no {what} named {name!r}; known: {listed}")


class AmbiguousDevice(LookupError):
    def __init__(self, name: str, candidates: list[str]) -> None:
        self.name, self.candidates = name, candidates
        super().__init__(f"{name!r} matches several devices ({', '.join(candidates)}); name one of them")


@dataclass
class LiveState:
    """Merged attributes of one device, bumped ``seq`` on every state message."""

    values: dict[str, Any] = field(default_factory=dict)
    seq: int = 0
    updated: float = 0.0
    availability: dict[str, bool] = field(default_factory=dict)  # topic -> online
    last_availability: Optional[bool] = None


class DeviceDirectory:
    def __init__(self) -> None:
        self._specs: dict[str, DeviceSpec] = {}
        self._live: dict[str, LiveState] = {}
        self.changed = threading.Condition()

    # -- writers (network thread) -----------------------------------------
    def upsert(self, spec: DeviceSpec) -> bool:
        """Add or replace a device; False if another announcement already drives
        the same command topic (Zigbee2MQTT with its HA discovery turned on)."""
        with self.changed:
            for other in self._specs.values():
                if other.uid != spec.uid and other.command_topic == spec.command_topic:
                    return False
            self._specs[spec.uid] = spec
            self._live.setdefault(spec.uid, LiveState())
            self.changed.notify_all()
            return True

    def remove_source(self, source_topic: str) -> None:
        """An empty retained config means the device was removed."""
        with self.changed:
            for uid in [u for u, s in self._specs.items() if s.source_topic == source_topic]:
                del self._specs[uid]
            self.changed.notify_all()

    def on_state(self, uid: str, values: dict[str, Any]) -> None:
        with self.changed:
            live = self._live.setdefault(uid, LiveState())
            live.values.update(values)
            live.seq += 1
            live.updated = time.monotonic()
            self.changed.notify_all()

    def on_availability(self, uid: str, topic: str, online: bool) -> None:
        with self.changed:
            live = self._live.setdefault(uid, LiveState())
            live.availability[topic] = online
            live.last_availability = online
            self.changed.notify_all()

    def poke(self) -> None:
        """Wake waiters (connection state changed)."""
        with self.changed:
            self.changed.notify_all()

    # -- readers -----------------------------------------------------------
    def devices(self, kind: Optional[str] = None) -> list[DeviceSpec]:
        with self.changed:
            return sorted((s for s in self._specs.values() if kind is None or s.kind == kind),
                          key=lambda s: s.name.lower())

    def snapshot(self, uid: str) -> tuple[dict[str, Any], int]:
        with self.changed:
            live = self._live.get(uid) or LiveState()
            return dict(live.values), live.seq

    def is_available(self, spec: DeviceSpec) -> bool:
        """Home Assistant's rule: no availability topics means always available;
        until a topic reports, it counts as unavailable."""
        if not spec.availability:
            return True
        with self.changed:
            live = self._live.get(spec.uid) or LiveState()
            states = [live.availability.get(a.topic) for a in spec.availability]
            if spec.availability_mode == "all":
                return all(s is True for s in states)
            if spec.availability_mode == "any":
                return any(s is True for s in states)
            return live.last_availability is True

    def availability_known(self, spec: DeviceSpec) -> bool:
        """Whether any availability report has arrived for this device yet."""
        with self.changed:
            live = self._live.get(spec.uid) or LiveState()
            return not spec.availability or bool(live.availability)

    def wait(self, predicate: Callable[[], bool], timeout: float) -> bool:
        with self.changed:
            return self.changed.wait_for(predicate, timeout=max(0.0, timeout))

    def resolve(self, kind: str, name: str) -> DeviceSpec:
        """Find a device of ``kind`` by name, friendly name or alias, ignoring
        case and separators; a unique partial match ('entrance') also works."""
        specs = self.devices(kind)
        want = normalize_name(name)
        exact = [s for s in specs if want in {normalize_name(label) for label in s.labels()}]
        if len(exact) == 1:
            return exact[0]
        if not exact and want:
            words = set(want.split())
            exact = [s for s in specs
                     if any(words <= set(normalize_name(label).split()) for label in s.labels())]
            if len(exact) == 1:
                return exact[0]
        if len(exact) > 1:
            raise AmbiguousDevice(name, [s.name for s in exact])
        raise UnknownDevice(kind, name, [s.name for s in specs])
