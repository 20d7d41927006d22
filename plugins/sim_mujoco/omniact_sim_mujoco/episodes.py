"""Scripted episodes for tests, benchmarks and monitor data sets: one
pick-and-place or one navigation, optionally perturbed, with frames captured
at every phase and the oracle's verdict at the end."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Sequence

from omniact_sdk.actions import SkillResult

from .perturb import Perturbation

if TYPE_CHECKING:
    import numpy as np

    from .oracle import OracleState
    from .world import SimWorld


@dataclass
class CapturedFrame:
    label: str  # "start", a phase name, or "end"
    sim_time: float
    images: dict[str, "np.ndarray"]


@dataclass
class Episode:
    result: SkillResult
    oracle: "OracleState"
    frames: list[CapturedFrame] = field(default_factory=list)
    wall_s: float = 0.0
    sim_s: float = 0.0

    def frame(self, label: str) -> CapturedFrame:
        return next(f for f in self.frames if f.label == label)

    @property
    def final(self) -> CapturedFrame:
        return self.frames[-1]


def _capture(world: "SimWorld", cameras: Sequence[str], label: str, size: tuple[int, int],
             depth: Sequence[str] = ()) -> CapturedFrame:
    images = {c: world.render(c, *size) for c in cameras}
    images.update({f"{c}_depth": world.render_depth(c, *size) for c in depth})  # float32 metres
    return CapturedFrame(label, world.time, images)


def run_pick_episode(world: "SimWorld", item: str, source: str, target: str, *,
                     perturbations: Sequence[Perturbation] = (), cameras: Sequence[str] = ("front", "wrist"),
                     size: tuple[int, int] = (320, 240), capture_phases: bool = True,
                     depth: Sequence[str] = ()) -> Episode:
    """Run ``pick_and_place(item, source, target)`` on a tabletop world. ``depth`` lists cameras whose
    depth frames are captured too, as ``<camera>_depth``."""
    from .drivers import SimArm, SimGripper
    from .expert import PickAndPlaceRun

    arm, gripper = SimArm(world=world, name="arm"), SimGripper(world=world, name="gripper")
    for d in (arm, gripper):
        d.configure()
        d.activate()
    try:
        for p in perturbations:
            world.perturbations.schedule(p)
        return _episode(world, cameras, size, capture_phases,
                        lambda: PickAndPlaceRun(world, arm, gripper, item, source, target).run(), depth)
    finally:
        arm.shutdown()
        gripper.shutdown()


def run_navigation_episode(world: "SimWorld", place: str, *, perturbations: Sequence[Perturbation] = (),
                           cameras: Sequence[str] = ("overview", "base_camera"), size: tuple[int, int] = (320, 240),
                           capture_phases: bool = True) -> Episode:
    """Run ``navigate_to(place)`` on a home world through the skill."""
    from omniact_sdk.skills import SkillContext

    from .drivers import SimBase
    from .skills import NavigateTo, NavigateToParams

    base = SimBase(world=world, name="base")
    base.configure()
    base.activate()
    try:
        for p in perturbations:
            world.perturbations.schedule(p)
        ctx = SkillContext(devices={"base": base})
        return _episode(world, cameras, size, capture_phases,
                        lambda: NavigateTo().execute(NavigateToParams(target_location=place), ctx))
    finally:
        base.shutdown()


def _episode(world: "SimWorld", cameras: Sequence[str], size: tuple[int, int], capture_phases: bool,
             body: Any, depth: Sequence[str] = ()) -> Episode:
    frames = [_capture(world, cameras, "start", size, depth)]

    def listener(phase: str, t: float) -> None:
        frames.append(_capture(world, cameras, phase, size, depth))

    if capture_phases:
        world.phase_listeners.append(listener)
    t0, s0 = time.perf_counter(), world.time
    try:
        result = body()
    finally:
        if capture_phases:
            world.phase_listeners.remove(listener)
    wall, sim = time.perf_counter() - t0, world.time - s0
    world.settle(0.5)
    frames.append(_capture(world, cameras, "end", size, depth))
    return Episode(result=result, oracle=world.oracle(), frames=frames, wall_s=wall, sim_s=sim)


def mean_abs_diff(a: "np.ndarray", b: "np.ndarray") -> float:
    """Mean absolute pixel difference (0-255) of two RGB frames."""
    import numpy as np

    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


__all__ = ["CapturedFrame", "Episode", "mean_abs_diff", "run_navigation_episode", "run_pick_episode"]

