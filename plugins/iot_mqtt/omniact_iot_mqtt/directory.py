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
    def __init__(self, name: str, candidates: list[str], message: str = "") -> None:
        self.name, self.candidates = name, candidates
        super().__init__(message or f"{name!r} matches several devices ({', '.join(candidates)}); name one of them")


class DeviceConflict(AmbiguousDevice):
    """Several announcements claim the same name (one may be fake or stale):
    each is named with its id and the topic it came from, and stays
    addressable by its id."""

    def __init__(self, name: str, specs: list[DeviceSpec]) -> None:
        self.sources = [{"name": s.name, "uid": s.uid, "protocol": s.protocol, "source": s.source_topic}
                        for s in specs]
        listed = "; ".join(f"id {s.uid!r} ({s.protocol}, announced on {s.source_topic or '?'})" for s in specs)
        super().__init__(name, [s.uid for s in specs],
                         f"name conflict: {len(specs)} devices announce the name {specs[0].name!r}: {listed}. "
                         "One may be fake or left over; check the announcements and address the right one by its id")


@dataclass
class LiveState:
    """Merged attributes of one device, bumped ``seq`` on every state message."""

    values: dict[str, Any] = field(default_factory=dict)
    seq: int = 0  # bumped by messages that may confirm a command
    updated: float = 0.0  # when any state message last arrived (monotonic)
    availability: dict[str, bool] = field(default_factory=dict)  # topic -> online
    last_availability: Optional[bool] = None


class DeviceDirectory:
    def __init__(self) -> None:
        self._specs: dict[str, DeviceSpec] = {}
        self._live: dict[str, LiveState] = {}
        self.changed = threading.Condition()

    # -- writers (network thread) -----------------------------------------
    def upsert(self, spec: DeviceSpec) -> bool:
        """Add or replace a device; False if a device of another protocol already
        drives the same command topic (Zigbee2MQTT with its HA discovery turned on:
        the same device twice)."""
        with self.changed:
            for other in self._specs.values():
                if (other.uid != spec.uid and other.command_topic == spec.command_topic
                        and other.protocol != spec.protocol):
                    return False
            self._specs[spec.uid] = spec
            self._live.setdefault(spec.uid, LiveState())
            self.changed.notify_all()
            return True

    def remove_source(self, source_topic: str, keep: tuple[str, ...] = ()) -> list[DeviceSpec]:
        """Drop the devices announced on ``source_topic`` (an empty retained
        config), except the uids in ``keep``; returns the dropped ones."""
        with self.changed:
            gone = [s for s in self._specs.values() if s.source_topic == source_topic and s.uid not in keep]
            for spec in gone:
                del self._specs[spec.uid]
            self.changed.notify_all()
            return gone

    def on_state(self, uid: str, values: dict[str, Any], confirming: bool = True) -> None:
        """A state message; ``confirming`` False (telemetry) updates the values
        without counting as an answer to a command."""
        with self.changed:
            live = self._live.setdefault(uid, LiveState())
            live.values.update(values)
            if confirming:
                live.seq += 1
            live.updated = time.monotonic()
            self.changed.notify_all()

    def state_age(self, uid: str) -> Optional[float]:
        """Seconds since the last state message; None if none arrived."""
        with self.changed:
            live = self._live.get(uid)
            return None if live is None or not live.updated else time.monotonic() - live.updated

    def updated_at(self, uid: str) -> float:
        """Monotonic time of the last state message (0.0: none yet)."""
        with self.changed:
            live = self._live.get(uid)
            return live.updated if live is not None else 0.0

    def conflicts(self) -> dict[str, list[DeviceSpec]]:
        """Names announced by more than one device, per kind: ``"light:living room light" -> specs``."""
        by_name: dict[str, list[DeviceSpec]] = {}
        with self.changed:
            for spec in self._specs.values():
                by_name.setdefault(f"{spec.kind}:{normalize_name(spec.name)}", []).append(spec)
        return {k: v for k, v in by_name.items() if len(v) > 1}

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
            if not spec.availability_required and not live.availability:
                return True  # availability reporting is optional for this device and none came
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
            return not spec.availability or not spec.availability_required or bool(live.availability)

    def wait(self, predicate: Callable[[], bool], timeout: float) -> bool:
        with self.changed:
            return self.changed.wait_for(predicate, timeout=max(0.0, timeout))

    def resolve(self, kind: str, name: str) -> DeviceSpec:
        """Find a device of ``kind`` by name, friendly name or alias, ignoring
        case and separators; a unique partial match ('entrance') also works."""
        specs = self.devices(kind)
        want = normalize_name(name)
        exact = [s for s in specs if want in {normalize_name(label) for label in s.all_labels()}]
        if len(exact) == 1:
            return exact[0]
        if len(exact) > 1 and len({normalize_name(s.name) for s in exact}) == 1:
            raise DeviceConflict(name, exact)
        if not exact and want:
            words = set(want.split())
            exact = [s for s in specs
                     if any(words <= set(normalize_name(label).split()) for label in s.labels())]
            if len(exact) == 1:
                return exact[0]
            if len(exact) > 1 and len({normalize_name(s.name) for s in exact}) == 1:
                raise DeviceConflict(name, exact)
        if len(exact) > 1:
            raise AmbiguousDevice(name, [s.name for s in exact])
        raise UnknownDevice(kind, name, [s.name for s in specs])
