"""The MuJoCo simulator as task suites see it (``omniact_register_simulators``,
the shape is :class:`omniact_sdk.simulation.Simulator`): fresh seeded worlds
per platform in a run's initial conditions, the perturbation kinds, the oracle.

Importing this module imports neither mujoco nor numpy.
"""

from __future__ import annotations

import random
import uuid
from typing import TYPE_CHECKING, Any, Mapping, Optional, Union, get_args

from omniact_sdk.plugins import hookimpl

from .perturb import PerturbationKind

if TYPE_CHECKING:
    from .registry import WorldRegistry
    from .scene import HomeScene, TabletopScene
    from .world import SimWorld

__all__ = ["MujocoSimulator", "MujocoRunWorld", "build_scene"]

PLATFORMS = {"manipulation": "tabletop", "navigation": "home"}


class MujocoRunWorld:
    """One run's :class:`SimWorld`, registered under ``key`` for the drivers."""

    def __init__(self, world: "SimWorld", key: str, registry: "WorldRegistry") -> None:
        self.world = world
        self.key = key
        self._registry = registry

    def schedule(self, perturbation: Mapping[str, Any]) -> None:
        from .perturb import Perturbation

        if perturbation.get("kind") not in MujocoSimulator.perturbation_kinds:
            raise ValueError(f"unknown perturbation kind {perturbation.get('kind')!r}; "
                             f"known: {', '.join(MujocoSimulator.perturbation_kinds)}")
        self.world.perturbations.schedule(Perturbation(**dict(perturbation)))

    def oracle(self) -> Any:
        return self.world.oracle()

    def close(self) -> None:
        self._registry.discard(self.key)  # closes the world too

    def __enter__(self) -> "MujocoRunWorld":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class MujocoSimulator:
    """The UR5e tabletop (``manipulation``) and the multi-room home (``navigation``)."""

    perturbation_kinds: tuple[str, ...] = get_args(PerturbationKind)
    platforms: Mapping[str, str] = PLATFORMS

    def open_world(self, platform: str, *, seed: int, initial: Optional[Mapping[str, Any]] = None,
                   key: Optional[str] = None, registry: Optional["WorldRegistry"] = None) -> MujocoRunWorld:
        from .registry import default_registry
        from .world import SimWorld

        if platform not in PLATFORMS:
            raise ValueError(f"unknown platform {platform!r}; this simulator has {', '.join(PLATFORMS)}")
        initial = dict(initial or {})
        world = SimWorld(build_scene(PLATFORMS[platform], seed, initial), seed=seed)
        try:
            for name in initial.get("absent") or ():  # taken out before the run: fires at once
                world.perturbations.schedule(_perturbation(kind="missing_at_start", target=name))
        except BaseException:
            world.close()
            raise
        registry = registry or default_registry()
        key = key or f"run-{platform}-{seed}-{uuid.uuid4().hex[:8]}"
        registry.put(key, world)
        return MujocoRunWorld(world, key, registry)


def _perturbation(**fields: Any) -> Any:
    from .perturb import Perturbation

    return Perturbation(**fields)


def build_scene(kind: str, seed: int, initial: Mapping[str, Any]) -> Union["TabletopScene", "HomeScene"]:
    """The scene description of ``kind`` with ``seed`` and the initial conditions
    (``layout`` for the tabletop; ``placements`` and ``base_start`` for the home)."""
    from . import scene as sc

    layout, placements, base_start = initial.get("layout"), dict(initial.get("placements") or {}), initial.get("base_start")
    if kind == "tabletop":
        if placements or base_start:
            raise ValueError("placements and base_start are for the home scene; the tabletop takes a layout")
        return sc.tabletop_scene(seed, [tuple(item) for item in layout] if layout is not None else None)
    if layout is not None:
        raise ValueError("layout is for the tabletop scene; the home takes placements")
    home = sc.home_scene(seed)
    objects = list(home.objects)
    rng = random.Random(f"placements:{seed}")
    for name, support in sorted(placements.items()):
        i = next((k for k, o in enumerate(objects) if o.name == name), None)
        if i is None:
            raise ValueError(f"placements: no object {name!r} in the home; objects: {', '.join(o.name for o in objects)}")
        f = home.furniture_named(support)
        # Somewhere on the middle half of the top, so it neither hangs over an edge nor sits dead centre.
        x = f.x + rng.uniform(-0.5, 0.5) * f.half[0]
        y = f.y + rng.uniform(-0.5, 0.5) * f.half[1]
        objects[i] = objects[i].model_copy(update={"x": round(x, 3), "y": round(y, 3), "support": support})
    update: dict[str, Any] = {"objects": tuple(objects)}
    if base_start:
        home.place(base_start)
        update["base_start"] = base_start
    return type(home).model_validate({**home.model_dump(), **update})


@hookimpl
def omniact_register_simulators(register: Any) -> None:
    register("sim_mujoco", MujocoSimulator())
