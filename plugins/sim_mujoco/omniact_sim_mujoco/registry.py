"""Which simulated world a device belongs to.

Devices share a world in one of two ways:

- explicitly: build a :class:`SimWorld` and pass ``world=`` to each driver
  (tests, benchmarks, examples, task suites do this; nothing global);
- by name, for devices built from a deployment file (which passes only a
  config): devices whose config says the same ``world`` key share one world,
  kept in a :class:`WorldRegistry`. The drivers use :func:`default_registry`
  (one per process) unless given another one with ``registry=``.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Literal, Optional

if TYPE_CHECKING:
    from .world import SimWorld

SceneKind = Literal["tabletop", "home"]


class WorldRegistry:
    """Named worlds; the first device to ask for a key builds its world."""

    def __init__(self) -> None:
        self._worlds: dict[str, "SimWorld"] = {}
        self._lock = threading.Lock()

    def get(self, key: str, *, scene: SceneKind, seed: Optional[int] = 0,
            realtime_factor: Optional[float] = None) -> "SimWorld":
        with self._lock:
            world = self._worlds.get(key)
            if world is None:
                from .world import SimWorld

                build = SimWorld.tabletop if scene == "tabletop" else SimWorld.home
                world = build(seed, realtime_factor=realtime_factor)
                self._worlds[key] = world
            elif world.kind != scene:
                raise ValueError(f"world {key!r} is a {world.kind} scene, but this device needs a {scene} scene; "
                                 f"give it another 'world' key")
            return world

    def put(self, key: str, world: "SimWorld") -> None:
        with self._lock:
            self._worlds[key] = world

    def discard(self, key: str) -> None:
        """Forget one world and close it (no-op for an unknown key)."""
        with self._lock:
            world = self._worlds.pop(key, None)
        if world is not None:
            world.close()

    def names(self) -> list[str]:
        return sorted(self._worlds)

    def close_all(self) -> None:
        with self._lock:
            worlds, self._worlds = list(self._worlds.values()), {}
        for w in worlds:
            w.close()


_DEFAULT = WorldRegistry()


def default_registry() -> WorldRegistry:
    """The per-process registry used by devices built from deployment files."""
    return _DEFAULT
