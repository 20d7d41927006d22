"""Seeded, scriptable fault and perturbation injection.

A :class:`Perturbation` says what happens (``kind``), to what (``target``) and
when: at a simulated time (``at_time``), when a skill enters a phase
(``phase``, plus ``delay`` sim seconds), or, with neither, at once. Skills
announce their phases through :meth:`SimWorld.phase`:

- pick_and_place: ``start, approach, descend, grasp, lift, carry, place, release, retreat``
- navigate_to: ``start, navigate, arrive``

Every firing is recorded as a :class:`PerturbationEvent` with its sim and wall
onset time, so preemption latency can be measured from ``events``.
"""

from __future__ import annotations

import math
import random
import time
from typing import TYPE_CHECKING, Any, Callable, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field

if TYPE_CHECKING:
    from .world import SimWorld

__all__ = ["DEFAULT_PHASE", "Perturbation", "PerturbationEvent", "PerturbationInjector", "PerturbationKind"]

PerturbationKind = Literal[
    "remove_object",  # the object vanishes (taken away) during execution
    "slip_after_lift",  # the grasp loosens: grip force and friction drop, physics lets it slide out
    "displace_before_grasp",  # the object is pushed aside before the fingers reach it
    "missing_at_start",  # the object is not there when the skill starts
    "block_corridor",  # an obstacle appears in a doorway of the home
    "camera_noise",  # Gaussian pixel noise on a camera from the onset on
    "lighting_change",  # the lights dim (or brighten) to `magnitude` of their level
]

#: When each kind fires if the spec gives neither a phase nor a time.
DEFAULT_PHASE: dict[str, Optional[str]] = {
    "remove_object": "carry",
    "slip_after_lift": "carry",
    "displace_before_grasp": "descend",
    "missing_at_start": None,
    "block_corridor": "navigate",
    "camera_noise": None,
    "lighting_change": None,
}

#: What each kind's failure is called in the oracle's and the skills' words.
EXPECTED_FAILURE: dict[str, str] = {
    "remove_object": "object removed during execution",
    "slip_after_lift": "object dropped after lift",
    "displace_before_grasp": "grasp missed the displaced object",
    "missing_at_start": "object not found at the source",
    "block_corridor": "navigation blocked",
    "camera_noise": "camera image degraded",
    "lighting_change": "lighting changed",
}


class Perturbation(BaseModel):
    """One scripted perturbation (data: task suites list them in their files)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: PerturbationKind
    target: str = Field(default="", description="object, corridor or camera; '' = the running skill's object, "
                                                 "the doorway on the base's route, or every camera")
    phase: Optional[str] = Field(default=None, description="fire when a skill enters this phase")
    skill: str = Field(default="", description="only for this skill's phases ('' = any)")
    at_time: Optional[float] = Field(default=None, ge=0, description="fire at this simulated time instead")
    delay: float = Field(default=0.0, ge=0, description="sim seconds after the phase starts")
    magnitude: Optional[float] = Field(default=None, description="displacement (m), noise sigma (0-255) or light scale")
    use_default_phase: bool = Field(default=True, description="with no phase/at_time, use DEFAULT_PHASE[kind]")


class PerturbationEvent(BaseModel):
    model_config = ConfigDict(extra="forbid")

    kind: PerturbationKind
    target: str
    trigger: str  # "phase:carry", "time", "now"
    sim_time: float
    wall_time: float  # time.monotonic() at onset
    detail: str = ""


class _Pending:
    def __init__(self, spec: Perturbation) -> None:
        self.spec = spec
        self.fire_at: Optional[float] = spec.at_time
        self.item = ""
        self.trigger = "time" if spec.at_time is not None else ""
        self.done = False


class PerturbationInjector:
    """Owned by a :class:`SimWorld`; all methods run under the world lock."""

    def __init__(self, world: "SimWorld", seed: int = 0) -> None:
        self.world = world
        self.rng = random.Random(f"perturb:{seed}")
        self.seed = seed
        self.events: list[PerturbationEvent] = []
        self._pending: list[_Pending] = []
        self._removed = 0

    def schedule(self, spec: Perturbation) -> None:
        """Arm a perturbation; one with no trigger (and no default phase) fires now."""
        if spec.phase is None and spec.at_time is None and spec.use_default_phase and DEFAULT_PHASE[spec.kind]:
            spec = spec.model_copy(update={"phase": DEFAULT_PHASE[spec.kind]})
        p = _Pending(spec)
        with self.world.lock:
            if spec.phase is None and spec.at_time is None:
                self._fire(p, self.world.time, "now")
            else:
                self._pending.append(p)

    def clear(self) -> None:
        with self.world.lock:
            self._pending.clear()

    @property
    def pending(self) -> list[Perturbation]:
        return [p.spec for p in self._pending if not p.done]

    def on_phase(self, phase: str, *, skill: str, item: str, t: float) -> None:
        for p in self._pending:
            s = p.spec
            if p.done or p.fire_at is not None or s.phase != phase or (s.skill and s.skill != skill):
                continue
            p.item = item
            p.trigger = f"phase:{phase}"
            p.fire_at = t + s.delay
            if s.delay == 0:
                self._fire(p, t, p.trigger)
        self._pending = [p for p in self._pending if not p.done]

    def update(self, t: float) -> None:
        for p in self._pending:
            if not p.done and p.fire_at is not None and t >= p.fire_at - 1e-9:
                self._fire(p, t, p.trigger or "time")
        self._pending = [p for p in self._pending if not p.done]

    # -- effects -------------------------------------------------------------
    def _fire(self, p: _Pending, t: float, trigger: str) -> None:
        p.done = True
        spec = p.spec
        target = spec.target or p.item
        detail = self._handler(spec.kind)(target, spec.magnitude)
        if isinstance(detail, tuple):
            target, detail = detail
        self.events.append(PerturbationEvent(kind=spec.kind, target=target, trigger=trigger, sim_time=t,
                                             wall_time=time.monotonic(), detail=detail))

    def _handler(self, kind: str) -> Callable[[str, Optional[float]], Any]:
        """The scene's own handler (``world.perturb_<kind>``), else the shared one here."""
        handler = getattr(self.world, f"perturb_{kind}", None) or getattr(self, f"_do_{kind}", None)
        if handler is None:
            from .world import SimWorld

            scenes = [w.kind for w in SimWorld.__subclasses__() if hasattr(w, f"perturb_{kind}")]
            raise LookupError(f"{kind} needs the {' or '.join(scenes) or 'another'} scene "
                              f"(this is the {self.world.kind} scene)")
        return handler

    def _need_object(self, target: str) -> str:
        if target not in self.world.object_names():
            raise LookupError(f"perturbation target {target!r} is not an object of the {self.world.kind} scene; "
                              f"objects: {', '.join(self.world.object_names())}")
        return target

    def _park(self, name: str) -> str:
        import numpy as np

        self._removed += 1
        self.world.set_object_pose(name, np.array(self.world.parking_spot(self._removed)))
        return f"{name} taken out of the scene"

    def _do_remove_object(self, target: str, magnitude: Optional[float]) -> str:
        return self._park(self._need_object(target))

    def _do_missing_at_start(self, target: str, magnitude: Optional[float]) -> str:
        return self._park(self._need_object(target))

    def _do_displace_before_grasp(self, target: str, magnitude: Optional[float]) -> str:
        import numpy as np

        name = self._need_object(target)
        dist = 0.07 if magnitude is None else float(magnitude)
        pos, rot = self.world.object_pose(name)
        yaw = math.atan2(rot[1, 0], rot[0, 0])
        region = self.world.displace_region(name, pos)
        start = self.rng.uniform(0, 2 * math.pi)
        for k in range(16):
            a = start + k * math.pi / 8
            new = pos + np.array([dist * math.cos(a), dist * math.sin(a), 0.005])
            if region is None or region(new[0], new[1]):
                self.world.set_object_pose(name, new, yaw=yaw)
                return f"{name} pushed {dist:.3f} m toward {math.degrees(a) % 360:.0f} deg"
        self.world.set_object_pose(name, pos + np.array([dist, 0.0, 0.005]), yaw=yaw)
        return f"{name} pushed {dist:.3f} m along +x"

    def _do_camera_noise(self, target: str, magnitude: Optional[float]) -> tuple[str, str]:
        import numpy as np

        sigma = 25.0 if magnitude is None else float(magnitude)
        cam = target or "*"
        if cam != "*" and cam not in self.world.camera_names():
            raise LookupError(f"unknown camera {cam!r}; cameras: {', '.join(self.world.camera_names())}")
        self.world.camera_effects[cam] = {"noise": sigma, "rng": np.random.default_rng(self.seed + len(self.events))}
        return cam, f"Gaussian noise sigma {sigma:g}"

    def _do_lighting_change(self, target: str, magnitude: Optional[float]) -> tuple[str, str]:
        m = self.world.model
        scale = 0.3 if magnitude is None else float(magnitude)
        m.light_diffuse[:] = m.light_diffuse * scale
        m.light_ambient[:] = m.light_ambient * scale
        m.vis.headlight.diffuse[:] = m.vis.headlight.diffuse * scale
        m.vis.headlight.ambient[:] = m.vis.headlight.ambient * scale
        return target or "all lights", f"light intensity scaled by {scale:g}"
