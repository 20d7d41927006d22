"""Entry points of the ``omniact`` group (both in this module, registered
under two names so a deployment can block either):

- ``sim_mujoco.drivers``: drivers ``sim_mujoco.arm``, ``sim_mujoco.gripper``,
  ``sim_mujoco.camera``, ``sim_mujoco.base``;
- ``sim_mujoco.strategies``: how the core's ``pick_and_place``, ``navigate_to``
  and ``get_observation`` run on simulated devices (the scripted expert, the
  world-stepping navigation, the segmentation detector).

Importing this module imports neither mujoco nor numpy.
"""

from __future__ import annotations

from typing import Any

from omniact_sdk.plugins import hookimpl


class _Drivers:
    @hookimpl
    def omniact_register_drivers(self, register: Any) -> None:
        register("sim_mujoco.arm", "omniact_sim_mujoco.drivers:SimArm")
        register("sim_mujoco.gripper", "omniact_sim_mujoco.drivers:SimGripper")
        register("sim_mujoco.camera", "omniact_sim_mujoco.drivers:SimCamera")
        register("sim_mujoco.base", "omniact_sim_mujoco.drivers:SimBase")


class _Strategies:
    @hookimpl
    def omniact_register_skill_strategies(self, register: Any) -> None:
        from .strategies import ScriptedExpertGrasp, SegmentationObservation, SimNavigation

        register(ScriptedExpertGrasp())
        register(SimNavigation())
        register(SegmentationObservation())


class _Names:
    @hookimpl
    def omniact_world_names(self, runtime: Any) -> Any:
        """The names this deployment's simulated scenes know."""
        from omniact_sdk.world import WorldNames

        from .names import scene_names

        names = WorldNames()
        seen: set[int] = set()
        for device in runtime.devices.values():
            world = getattr(device, "_world", None)
            if world is None or id(world) in seen:
                continue
            seen.add(id(world))
            names.extend(scene_names(world.scene))
        return names if names.keys() else None

    @hookimpl
    def omniact_monitor_calibration(self, runtime: Any) -> Any:
        """The static calibration of every simulated camera device, for any monitor
        that takes one (a dict; None without simulated cameras)."""
        from .drivers import SimCamera

        by_world: dict[int, tuple[Any, dict[str, str]]] = {}
        # Home cameras watch navigation, where only "no progress" is judged: no regions needed.
        merged: dict[str, Any] = {"cameras": {}, "objects": {}, "places": {}}
        for name, device in runtime.devices.items():
            if not isinstance(device, SimCamera) or device._world is None:
                continue
            if device._world.kind == "tabletop":
                world, cams = by_world.setdefault(id(device._world), (device._world, {}))
                # A depth-stream device is the depth camera of its scene camera (role "depth").
                key = f"{device.config.camera}_depth" if device.config.stream == "depth" else device.config.camera
                cams[key] = name
            else:
                merged["cameras"][name] = {"role": "fixed", "regions": {}}
        if not by_world and not merged["cameras"]:
            return None
        from .calibration import scene_calibration

        for world, cams in by_world.values():
            sample = next(d for d in runtime.devices.values() if isinstance(d, SimCamera) and d._world is world)
            colour = [c for c in cams if not c.endswith("_depth")]
            cal = scene_calibration(world, [c for c in colour if c != "wrist"], [c for c in colour if c == "wrist"],
                                    width=sample.config.width, height=sample.config.height, names=cams,
                                    depth=[c[:-6] for c in cams if c.endswith("_depth") and c != "wrist_depth"],
                                    wrist_depth=["wrist"] if "wrist_depth" in cams else [])
            dumped = cal.model_dump(mode="json")
            merged["cameras"].update(dumped["cameras"])
            merged["objects"].update(dumped["objects"])
            merged["places"].update(dumped["places"])
        return merged


class _DriversAndNames(_Drivers, _Names):
    pass


drivers = _DriversAndNames()
strategies = _Strategies()
