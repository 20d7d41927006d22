"""Fixtures: a MuJoCo home world, its simulated base, and the package's
loopback rosbridge v2 server playing Nav2 over that base (real websocket on
loopback; the driver talks to it through an unmodified roslibpy)."""

from __future__ import annotations

import os
from typing import Any, Callable, Iterator

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def home_world() -> Iterator[Any]:
    from omniact_sim_mujoco.world import SimWorld

    world = SimWorld.home(0, realtime_factor=5.0)
    yield world
    world.close()


@pytest.fixture
def sim_base(home_world: Any) -> Iterator[Any]:
    """The simulated base the loopback Nav2 drives (the robot behind rosbridge)."""
    from omniact_sim_mujoco.drivers import SimBase

    base = SimBase(world=home_world, name="robot")
    base.configure()
    base.activate()
    yield base
    base.shutdown()


@pytest.fixture
def make_server(sim_base: Any) -> Iterator[Callable[..., Any]]:
    """``make_server(port=0, **options)``: a started loopback rosbridge server."""
    from omniact_nav2.loopback import RosbridgeServer

    made: list[Any] = []

    def make(port: int = 0, **kw: Any) -> Any:
        server = RosbridgeServer(sim_base, port=port, **kw).start()
        made.append(server)
        return server

    yield make
    for s in made:
        s.close()


@pytest.fixture
def rosbridge(make_server: Callable[..., Any]) -> Any:
    return make_server()
