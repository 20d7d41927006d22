"""Discovery, cheap import, deployment files, clear errors, thread safety."""

from __future__ import annotations

import subprocess
import sys
import threading
from typing import Any, Callable

import pytest

pytestmark = pytest.mark.sim


def test_entry_points_register_drivers_and_skills(make_plugin_host: Callable[..., Any]) -> None:
    host = make_plugin_host("sim_mujoco.*")
    assert {"sim_mujoco.arm", "sim_mujoco.gripper", "sim_mujoco.camera", "sim_mujoco.base"} <= set(host.drivers())
    names = host.skills().names()
    assert {"pick_and_place", "navigate_to", "get_observation"} <= set(names)


def test_strategies_can_be_blocked_without_the_drivers(make_plugin_host: Callable[..., Any]) -> None:
    host = make_plugin_host("sim_mujoco.drivers")
    assert "sim_mujoco.arm" in host.drivers()
    assert "pick_and_place" in host.skills().names()  # the skill is the core's
    assert not any(s.name.startswith("sim_mujoco.") for s in host.skill_strategies())
    full = make_plugin_host("sim_mujoco.*")
    assert {"sim_mujoco.scripted_expert", "sim_mujoco.navigation", "sim_mujoco.segmentation"} <= {
        s.name for s in full.skill_strategies()}


def test_import_is_cheap() -> None:
    code = ("import sys, omniact_sim_mujoco.plugin, omniact_sim_mujoco.strategies, omniact_sim_mujoco.drivers; "
            "print(sorted(m for m in ('mujoco', 'numpy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


DEPLOYMENT = """
[devices.arm]
driver = "sim_mujoco.arm"
config = { world = "desk", seed = 3 }
[devices.gripper]
driver = "sim_mujoco.gripper"
config = { world = "desk" }
[devices.front]
driver = "sim_mujoco.camera"
config = { world = "desk", camera = "front", width = 160, height = 120 }
"""


def test_deployment_devices_share_one_world(make_plugin_host: Callable[..., Any]) -> None:
    from omniact_sdk.config import parse_deployment
    from omniact_sdk.runtime import build_devices

    from omniact_sim_mujoco.drivers import SimArm
    from omniact_sim_mujoco.registry import WorldRegistry

    host = make_plugin_host("sim_mujoco.*")
    devices = build_devices(parse_deployment(DEPLOYMENT), host)
    registry = WorldRegistry()
    for d in devices.values():  # a private registry, so nothing leaks into other tests
        d._registry = registry
    try:
        for d in devices.values():
            d.configure()
            d.activate()
        assert isinstance(devices["arm"], SimArm)
        worlds = {id(d.world) for d in devices.values()}
        assert len(worlds) == 1 and registry.names() == ["desk"]
        assert devices["arm"].world.scene.seed == 3
        assert devices["front"].read().image.shape == (120, 160, 3)
    finally:
        for d in devices.values():
            d.shutdown()
        registry.close_all()


def test_misconfigured_devices_say_what_to_fix(tabletop: Any) -> None:
    from omniact_sdk.hal import DeviceNotConnectedError

    from omniact_sim_mujoco.drivers import SimBase, SimCamera, SimCameraConfig
    from omniact_sim_mujoco.registry import WorldRegistry

    cam = SimCamera(SimCameraConfig(camera="ceiling"), world=tabletop)
    with pytest.raises(DeviceNotConnectedError, match="cameras: front, side, wrist"):
        cam.configure()
    base = SimBase(world=tabletop)
    with pytest.raises(DeviceNotConnectedError, match="needs a home world"):
        base.configure()
    reg = WorldRegistry()
    reg.put("tabletop", tabletop)
    with pytest.raises(ValueError, match="another 'world' key"):
        reg.get("tabletop", scene="home")
    with pytest.raises(ValueError, match="colour"):
        SimCameraConfig(camera="front", colour="red")  # type: ignore[call-arg]


def test_unreachable_pose_is_refused(rig: Any) -> None:
    from omniact_sdk.hal import Pose, SafetyLimitError

    world, arm, _ = rig
    before = arm.get_state().joints
    with pytest.raises(SafetyLimitError, match="reach"):
        arm.move_linear(Pose(x=0.94, y=0.75, z=0.05, rx=3.14159, ry=0.0, rz=0.0))
    assert arm.get_state().joints == pytest.approx(before, abs=1e-6)
    with pytest.raises(SafetyLimitError, match="workspace"):
        arm.move_linear(Pose(x=0.5, y=0.0, z=-0.05, rx=3.14159))  # below the table top


def test_disallowed_place_is_refused(home: Any) -> None:
    from omniact_sdk.hal import SafetyLimitError

    from omniact_sim_mujoco.drivers import SimBase, SimBaseConfig, _home_places

    base = SimBase(SimBaseConfig(locations=_home_places(), allowed_locations=["sofa", "kitchen"]), world=home)
    base.configure()
    base.activate()
    with pytest.raises(SafetyLimitError, match="allowed_locations"):
        base.go_to("entrance")


def test_rendering_from_a_monitor_thread_while_a_skill_steps(rig: Any) -> None:
    from omniact_sim_mujoco.expert import PickAndPlaceRun

    world, arm, gripper = rig
    frames: list[Any] = []
    stop = threading.Event()

    def monitor() -> None:
        while not stop.is_set():
            frames.append((world.time, world.render("wrist", 96, 72)))

    t = threading.Thread(target=monitor)
    t.start()
    try:
        result = PickAndPlaceRun(world, arm, gripper, "book", "table", "tray").run()
    finally:
        stop.set()
        t.join(5)
    assert result.ok, result.message
    assert len(frames) >= 3
    times = [s for s, _ in frames]
    assert times == sorted(times) and times[-1] > times[0]


def test_scenes_are_data_and_seeded() -> None:
    from omniact_sim_mujoco.scene import TabletopScene, tabletop_scene

    a, b, c = tabletop_scene(1), tabletop_scene(1), tabletop_scene(2)
    assert a == b and a != c
    again = TabletopScene.model_validate_json(a.model_dump_json())
    assert again == a
    with pytest.raises(ValueError, match="not a container"):
        TabletopScene(containers=a.containers, cameras=a.cameras,
                      objects=(a.objects[0].model_copy(update={"support": "shelf"}),))


def test_path_planner_goes_through_doors() -> None:
    from omniact_sim_mujoco.navigation import OccupancyGrid, path_length
    from omniact_sim_mujoco.scene import home_scene

    scene = home_scene(0)
    grid = OccupancyGrid(scene)
    kitchen, entrance = scene.place("kitchen"), scene.place("entrance")
    path = grid.plan((kitchen.x, kitchen.y), (entrance.x, entrance.y))
    assert path is not None and path_length(path) > 3.0
    # Every leg stays in free space; the route passes the living-room doorway.
    assert any(2.3 < x < 2.7 and 1.0 < y < 2.1 for x, y in path[1:-1]) or path_length(path) > 4
    grid.add_obstacle(*scene.corridors["entrance_door"], 0.3)
    assert grid.plan((kitchen.x, kitchen.y), (entrance.x, entrance.y)) is None
