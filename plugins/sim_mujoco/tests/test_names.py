"""The sim plugin tells planners what its scenes contain when a runtime starts."""

from omniact_sdk.config import parse_deployment
from omniact_sdk.runtime import Runtime

from omniact_sim_mujoco.names import scene_names
from omniact_sim_mujoco.scene import home_scene, tabletop_scene


def test_scene_names_cover_objects_containers_places():
    desk = scene_names(tabletop_scene(None))
    assert any(n.startswith("pillbox|") for n in desk["objects"])
    assert {"tray", "basket"} <= set(desk["containers"])
    home = scene_names(home_scene(None))
    assert "entrance" in home["places"] and "living room|living_room" in home["places"]
    assert any(n.startswith("umbrella") for n in home["objects"])


def test_runtime_world_gets_scene_names(make_plugin_host, tmp_path):
    dep = parse_deployment({"devices": {
        "arm": {"driver": "sim_mujoco.arm", "config": {"world": f"names-{tmp_path.name}"}},
    }})
    with Runtime(dep, host=make_plugin_host("sim_mujoco.*")) as rt:
        world = rt.world_names()
        assert "basket" in world["containers"] and world["objects"]
