"""The names a deployment knows, for planner grounding: devices, places,
objects, containers, agents, plus lists a plugin keeps of its own
(``light_devices``, ``options``, ``located``, ...).

An entry may carry aliases after ``|``: ``"living room|living-room|lounge"``;
the first name is canonical and is what planners put into skill parameters.
Plugins contribute through the ``omniact_world_names(runtime)`` hook, the
runtime combines the contributions (:meth:`WorldNames.extend`), lends the
aliases callers add (:meth:`WorldNames.lend_aliases`), and
``[settings.world]`` replaces any key at the end.

No pydantic here: ``import omniact_sdk`` stays light.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Optional

__all__ = ["WORLD_KEYS", "WorldNames"]

#: The lists every deployment may have; plugins may add keys of their own.
WORLD_KEYS = ("devices", "places", "objects", "containers", "agents")


def _names(entry: str) -> list[str]:
    return [n.strip() for n in entry.split("|") if n.strip()]


@dataclass
class WorldNames:
    """Name lists by key (``"canonical|alias"`` entries)."""

    devices: list[str] = field(default_factory=list)
    places: list[str] = field(default_factory=list)
    objects: list[str] = field(default_factory=list)
    containers: list[str] = field(default_factory=list)
    agents: list[str] = field(default_factory=list)
    #: Lists a plugin keeps of its own, by key.
    other: dict[str, list[str]] = field(default_factory=dict)

    @classmethod
    def from_mapping(cls, names: Optional[Mapping[str, Iterable[str]]]) -> "WorldNames":
        """From ``{key: [entries]}`` (a planner's world dict, a ``[settings.world]`` table)."""
        out = cls()
        for key, entries in (names or {}).items():
            if isinstance(entries, str) or not all(isinstance(e, str) for e in entries):
                raise TypeError(f"world names {key!r}: expected a list of strings")
            out.get(str(key)).extend(entries)
        return out

    def get(self, key: str) -> list[str]:
        """The (mutable) list under ``key``; made empty on first use."""
        if key in WORLD_KEYS:
            return getattr(self, key)
        return self.other.setdefault(key, [])

    def keys(self) -> list[str]:
        return [k for k in (*WORLD_KEYS, *self.other) if self.get(k)]

    def as_dict(self) -> dict[str, list[str]]:
        """``{key: [entries]}`` for the keys that have any, as planners take it."""
        return {k: list(self.get(k)) for k in self.keys()}

    def extend(self, other: "WorldNames | Mapping[str, Iterable[str]]") -> "WorldNames":
        """Add every entry of ``other`` not already present verbatim, in order
        (how plugin contributions combine). Returns self."""
        other = other if isinstance(other, WorldNames) else WorldNames.from_mapping(other)
        for key in other.keys():
            bucket = self.get(key)
            bucket.extend(e for e in dict.fromkeys(other.get(key)) if e not in bucket)
        return self

    def lend_aliases(self, other: "WorldNames | Mapping[str, Iterable[str]]") -> "WorldNames":
        """Add ``other``'s entries without duplicating names: an entry sharing a name
        (case-insensitive) with existing ones lends them its aliases; an unknown one
        is appended. Returns self."""
        other = other if isinstance(other, WorldNames) else WorldNames.from_mapping(other)
        for key in other.keys():
            bucket = self.get(key)
            for entry in other.get(key):
                new = _names(entry)
                wanted = {n.lower() for n in new}
                hits = [i for i, old in enumerate(bucket) if {n.lower() for n in old.split("|")} & wanted]
                if not hits:
                    bucket.append("|".join(new))
                    continue
                for i in hits:
                    have = bucket[i].split("|")
                    lowered = {h.lower() for h in have}
                    bucket[i] = "|".join(have + [n for n in new if n.lower() not in lowered])
        return self

    def replace(self, table: Mapping[str, Any]) -> "WorldNames":
        """Replace whole keys (``[settings.world]``). Returns self."""
        for key, entries in table.items():
            if isinstance(entries, str) or not isinstance(entries, (list, tuple)) or \
                    not all(isinstance(e, str) for e in entries):
                raise TypeError(f"{key}: expected a list of names")
            self.get(str(key))[:] = list(entries)
        return self
