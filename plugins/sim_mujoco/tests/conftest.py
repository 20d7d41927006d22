"""Shared fixtures: worlds are built per test and closed afterwards."""

from __future__ import annotations

import os
from typing import Any, Callable, Iterator

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def make_world() -> Iterator[Callable[..., Any]]:
    from omniact_sim_mujoco.world import SimWorld

    made: list[SimWorld] = []

    def make(kind: str = "tabletop", seed: int | None = 0, **kwargs: Any) -> SimWorld:
        w = SimWorld.tabletop(seed, **kwargs) if kind == "tabletop" else SimWorld.home(seed, **kwargs)
        made.append(w)
        return w

    yield make
    for w in made:
        w.close()


@pytest.fixture
def tabletop(make_world: Callable[..., Any]) -> Any:
    return make_world("tabletop", 0)


@pytest.fixture
def home(make_world: Callable[..., Any]) -> Any:
    return make_world("home", 0)


def active(device: Any) -> Any:
    device.configure()
    device.activate()
    return device


@pytest.fixture(name="activate")
def activate_fixture() -> Callable[[Any], Any]:
    """configure() + activate() a device and return it."""
    return active


@pytest.fixture
def rig(tabletop: Any) -> tuple[Any, Any, Any]:
    """(world, arm, gripper), active."""
    from omniact_sim_mujoco.drivers import SimArm, SimGripper

    arm = active(SimArm(world=tabletop, name="arm"))
    gripper = active(SimGripper(world=tabletop, name="gripper"))
    yield tabletop, arm, gripper
    arm.shutdown()
    gripper.shutdown()
