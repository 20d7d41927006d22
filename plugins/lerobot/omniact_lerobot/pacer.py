"""The control clock of a policy rollout: one tick per ``1/fps``.

On hardware a tick is wall time. On a simulated arm (one whose ``world`` can
``run_for``) the strategy steps the world itself for each tick, so a rollout
is reproducible and runs faster than real time, as the scripted expert does;
it also announces the phases it can infer from the gripper (``start``,
``grasp``, ``lift``, ``carry``, ``release``) so the simulator's phase-bound
perturbations fire during a policy run too.
"""

from __future__ import annotations

import contextlib
import time
from typing import TYPE_CHECKING, Any, Iterator, Optional

if TYPE_CHECKING:
    from omniact_sdk.skills import CancelToken

__all__ = ["Pacer", "SimPacer", "WallPacer", "pacer_for"]


class Pacer:
    def __init__(self, dt: float) -> None:
        self.dt = dt

    @contextlib.contextmanager
    def running(self) -> Iterator[None]:
        yield

    def tick(self, cancel: Optional["CancelToken"]) -> bool:
        """Wait out one control period; False if cancelled meanwhile."""
        raise NotImplementedError

    def phase(self, name: str, item: str = "") -> None:
        """Tell whoever listens which phase the rollout is in (a no-op on hardware)."""

    def now(self) -> float:
        raise NotImplementedError


class WallPacer(Pacer):
    def __init__(self, dt: float) -> None:
        super().__init__(dt)
        self._next = time.monotonic()

    def tick(self, cancel: Optional["CancelToken"]) -> bool:
        self._next += self.dt
        wait = max(0.0, self._next - time.monotonic())
        if wait == 0.0:  # fell behind (slow inference): restart the clock instead of racing
            self._next = time.monotonic()
        if cancel is None:
            time.sleep(wait)
            return True
        return not cancel.wait(wait) and not cancel.cancelled

    def now(self) -> float:
        return time.monotonic()


class SimPacer(Pacer):
    def __init__(self, world: Any, dt: float) -> None:
        super().__init__(dt)
        self.world = world

    @contextlib.contextmanager
    def running(self) -> Iterator[None]:
        with self.world.driving():
            yield

    def tick(self, cancel: Optional["CancelToken"]) -> bool:
        return self.world.run_for(self.dt, cancel=cancel) != "cancelled"

    def phase(self, name: str, item: str = "") -> None:
        self.world.phase(name, skill="pick_and_place", item=item)

    def now(self) -> float:
        return float(self.world.time)


def pacer_for(arm: Any, fps: float) -> Pacer:
    world = getattr(arm, "_world", None)  # the sim drivers keep their world there (None on hardware)
    if world is not None and callable(getattr(world, "run_for", None)) and callable(getattr(world, "driving", None)):
        return SimPacer(world, 1.0 / fps)
    return WallPacer(1.0 / fps)
