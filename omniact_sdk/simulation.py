"""What a simulator offers to task suites and benchmarks, so that they run on
any simulator that implements ``omniact_register_simulators`` (the MuJoCo plugin
is one). The core only declares the shape; it imports no simulator.

A run asks the simulator for a fresh world of a platform (``"manipulation"``,
``"navigation"``), seeded and in the run's initial conditions; the world is
registered under :attr:`SimulatedWorld.key`, which the simulator's drivers take
as their ``world`` setting. Perturbations are plain mappings with a ``kind``
from :attr:`Simulator.perturbation_kinds`; :meth:`SimulatedWorld.oracle` is
the ground truth the scorer reads (evaluation only, never shown to the agent).
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Protocol, runtime_checkable

__all__ = ["SimulatedWorld", "Simulator"]


@runtime_checkable
class SimulatedWorld(Protocol):
    """One live world of a run."""

    #: What the simulator's device configs name as ``world``.
    key: str

    def schedule(self, perturbation: Mapping[str, Any]) -> None:
        """Arm one perturbation (``{"kind": ..., "target": ..., ...}``); an unknown kind raises ``ValueError``."""

    def oracle(self) -> Any:
        """The ground truth now: a pydantic model or a mapping (objects, containers, base, gripper)."""

    def close(self) -> None:
        """Unregister and free the world."""


@runtime_checkable
class Simulator(Protocol):
    """A simulator as task suites see it."""

    #: Every perturbation kind :meth:`SimulatedWorld.schedule` accepts.
    perturbation_kinds: tuple[str, ...]
    #: The platforms it simulates and the scene each one runs in: ``{"manipulation": "tabletop", ...}``.
    platforms: Mapping[str, str]

    def open_world(self, platform: str, *, seed: int, initial: Optional[Mapping[str, Any]] = None,
                   key: Optional[str] = None) -> SimulatedWorld:
        """A fresh world for ``platform`` with ``seed`` and the initial conditions
        (``layout``, ``placements``, ``absent``, ``base_start``; see docs/tasks.md),
        registered under ``key`` (default: a fresh one)."""
