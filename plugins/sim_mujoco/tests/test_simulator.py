"""Scenes in a run's initial conditions (what task suites ask for through
``MujocoSimulator.open_world``)."""

from __future__ import annotations

import pytest

from omniact_sim_mujoco.simulator import MujocoSimulator, build_scene


def InitialConditions(**kw):  # the suite's initial conditions reach the simulator as a plain mapping
    return kw


def test_home_placements_and_start() -> None:
    scene = build_scene("home", 3, InitialConditions(placements={"book": "sofa"}, base_start="kitchen"))
    book = next(o for o in scene.objects if o.name == "book")
    sofa = scene.furniture_named("sofa")
    assert book.support == "sofa" and abs(book.x - sofa.x) <= sofa.half[0] and abs(book.y - sofa.y) <= sofa.half[1]
    assert scene.base_start == "kitchen"
    with pytest.raises(ValueError, match="no object 'teapot'"):
        build_scene("home", 0, InitialConditions(placements={"teapot": "sofa"}))
    with pytest.raises(KeyError):
        build_scene("home", 0, InitialConditions(base_start="garage"))
    with pytest.raises(ValueError, match="layout is for the tabletop"):
        build_scene("home", 0, InitialConditions(layout=[("cup", "cup", "tray")]))


def test_tabletop_layout() -> None:
    scene = build_scene("tabletop", 2, InitialConditions(layout=[("remote", "remote", "table"), ("cup", "cup", "tray")]))
    assert {(o.name, o.support) for o in scene.objects} == {("remote", "table"), ("cup", "tray")}
    with pytest.raises(ValueError, match="placements and base_start are for the home"):
        build_scene("tabletop", 0, InitialConditions(base_start="sofa"))


def test_the_plugin_registers_the_simulator() -> None:
    from omniact_sdk.plugins import PluginHost

    sim = PluginHost().simulators()["sim_mujoco"]
    assert isinstance(sim, MujocoSimulator)
    assert sim.platforms == {"manipulation": "tabletop", "navigation": "home"}


@pytest.mark.sim
def test_open_world_takes_absent_objects_out_and_checks_kinds() -> None:
    from omniact_sim_mujoco.registry import WorldRegistry

    registry = WorldRegistry()
    with MujocoSimulator().open_world("navigation", seed=1, initial={"absent": ["umbrella"]},
                                      key="w", registry=registry) as world:
        assert registry.names() == ["w"] and world.key == "w"
        with pytest.raises(ValueError, match="unknown perturbation kind 'earthquake'"):
            world.schedule({"kind": "earthquake"})
        world.world.settle(0.05)
        assert [e.kind for e in world.oracle().perturbations] == ["missing_at_start"]
    assert registry.names() == []
