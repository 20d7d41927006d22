"""The simulator's strategies for the core's physical skills (privileged:
they step the MuJoCo world themselves and may read the scene):

- ``sim_mujoco.scripted_expert`` runs ``pick_and_place`` with the scripted
  expert (:mod:`.expert`) on a sim arm and any gripper in its world;
- ``sim_mujoco.navigation`` runs ``navigate_to``, stepping the world tick by
  tick so a run is reproducible, announcing the phases perturbations bind to;
- ``sim_mujoco.segmentation`` runs ``get_observation``: the detector counts
  each object's pixels in a segmentation render of the same camera.

Each accepts only simulated devices, so a real arm or base in the same
deployment gets the core's generic strategy.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Mapping, Optional

from pydantic import BaseModel, ConfigDict, Field

from omniact_sdk.actions import ResultCode, SkillResult
from omniact_sdk.config import section
from omniact_sdk.hal import Arm, Camera, Gripper, MobileBase, NavStatus, SafetyLimitError
from omniact_sdk.physical import (
    GetObservationParams, GraspStrategy, NavigateToParams, NavigationStrategy, ObservationStrategy,
    PickAndPlaceParams, physical_settings,
)
from omniact_sdk.skills import SkillContext

from .drivers import SimArm, SimBase, SimCamera, SimGripper

if TYPE_CHECKING:
    from .world import SimWorld

__all__ = ["ScriptedExpertGrasp", "SegmentationObservation", "SimNavigation", "SimSkillSettings"]


class SimSkillSettings(BaseModel):
    """``[settings.sim_mujoco]`` (device choice is in ``[settings.skills]``)."""

    model_config = ConfigDict(extra="forbid")

    frames_dir: Optional[str] = Field(default=None, description="if set, get_observation writes its frames here as PNG")


class ScriptedExpertGrasp(GraspStrategy):
    name = "sim_mujoco.scripted_expert"

    def accepts(self, arm: Arm, gripper: Gripper) -> bool:
        # Any gripper on a sim arm: the sim gripper, or a hardware driver whose far
        # end drives the world's fingers (the Robotiq RTU stand-in backed by the sim gripper).
        return isinstance(arm, SimArm) and isinstance(gripper, Gripper)

    def pick_and_place(self, arm: Arm, gripper: Gripper, params: PickAndPlaceParams,
                       ctx: SkillContext) -> SkillResult:
        from .expert import PickAndPlaceRun, resolve_item
        from .tabletop import container_of

        assert isinstance(arm, SimArm)
        world = arm.world
        if isinstance(gripper, SimGripper) and gripper.world is not world:
            return SkillResult.failure(ResultCode.UNAVAILABLE,
                                       f"arm {arm.name!r} and gripper {gripper.name!r} are in different worlds")
        source = params.source
        if not source.strip():
            obj = resolve_item(world, params.item_name)
            source = container_of(world, obj) if obj else "table"
        run = PickAndPlaceRun(world, arm, gripper, params.item_name, source, params.target,
                              cancel=ctx.cancel, progress=ctx.progress, skill="pick_and_place")
        return run.run()


class SimNavigation(NavigationStrategy):
    name = "sim_mujoco.navigation"

    def accepts(self, base: MobileBase) -> bool:
        return isinstance(base, SimBase)

    def navigate(self, base: MobileBase, params: NavigateToParams, ctx: SkillContext) -> SkillResult:
        assert isinstance(base, SimBase)
        skill = "navigate_to"
        world = base.world
        if params.with_item.strip().lower() not in ("", "none"):
            return SkillResult.failure(ResultCode.REJECTED, f"carrying {params.with_item!r} is not supported by the "
                                                            "simulated base; use with_item='none'")
        try:
            place, _ = base.resolve(params.target_location)
        except SafetyLimitError as exc:
            return SkillResult.failure(ResultCode.REJECTED, str(exc))
        except LookupError as exc:
            return SkillResult.failure(ResultCode.NOT_FOUND, str(exc))
        rig = world.base
        t0 = world.time
        with world.driving():
            world.phase("start", skill=skill, item=place)
            ctx.progress(0.0, "start")
            state = base.go_to(place, wait=False)
            if state.status is NavStatus.BLOCKED:
                return SkillResult.failure(ResultCode.FAILED, f"navigation blocked: {state.message}", location=place,
                                           status=state.status.value)
            from .navigation import path_length

            p = rig.pose2d()
            total = max(path_length([(p.x, p.y)] + list(rig.waypoints)), 1e-3)
            world.phase("navigate", skill=skill, item=place)
            marks = {"next": world.time}

            def done() -> bool:
                if world.time >= marks["next"]:
                    marks["next"] = world.time + 0.5
                    q = rig.pose2d()
                    left = path_length([(q.x, q.y)] + list(rig.waypoints)) if rig.waypoints else 0.0
                    ctx.progress(min(0.99, 1.0 - left / total), "navigate")
                return rig.status is not NavStatus.MOVING

            out = world.run_until(done, cancel=ctx.cancel, timeout=max(60.0, 4 * total / base.config.max_speed))
            if out == "cancelled":
                base.cancel()
                world.run_until(lambda: not rig.active, timeout=2.0)
                return SkillResult.failure(ResultCode.CANCELLED, f"navigation to {place} cancelled",
                                           location=base.status().location, sim_time=round(world.time, 3))
            if out == "timeout":
                base.cancel()
                world.run_until(lambda: not rig.active, timeout=2.0)
                return SkillResult.failure(ResultCode.TIMEOUT, f"did not reach {place} in time")
            world.run_until(lambda: not rig.active, timeout=2.0)
            st = base.status()
            data: dict[str, Any] = dict(location=st.location, target=place, status=st.status.value,
                                        distance=round(rig.distance, 3), sim_duration=round(world.time - t0, 3))
            if st.status is NavStatus.ARRIVED:
                world.phase("arrive", skill=skill, item=place)
                ctx.progress(1.0, "arrived")
                return SkillResult.success(f"arrived at the {place}", **data)
            return SkillResult.failure(ResultCode.FAILED, f"navigation blocked: {st.message}", **data)


class SegmentationObservation(ObservationStrategy):
    name = "sim_mujoco.segmentation"

    def accepts(self, cameras: Mapping[str, Camera]) -> bool:
        return any(isinstance(c, SimCamera) for c in cameras.values())

    def observe(self, cameras: Mapping[str, Camera], params: GetObservationParams,
                ctx: SkillContext) -> SkillResult:
        skills = physical_settings(ctx)
        frames_dir = skills.frames_dir or section(ctx.settings, "sim_mujoco", SimSkillSettings).frames_dir
        cams = [c for c in cameras.values() if isinstance(c, SimCamera)]
        base = (next(iter(ctx.devices_of(SimBase).values()), None) if not skills.base
                else ctx.devices.get(skills.base))
        arm = next(iter(ctx.devices_of(SimArm).values()), None) if not skills.arm else ctx.devices.get(skills.arm)
        base = base if isinstance(base, SimBase) else None
        arm = arm if isinstance(arm, SimArm) else None
        target = params.target.strip()
        active_base = base if base is not None and base.is_active else None
        active_arm = arm if arm is not None and arm.is_active else None
        world: Optional["SimWorld"] = None
        # Both platforms in one deployment: a home name means the base's view.
        if active_base is not None and (active_arm is None or self._is_home_name(active_base.world, target)):
            world = active_base.world
        elif active_arm is not None:
            world = active_arm.world
        elif cams:
            world = cams[0].world
        if world is None:
            return SkillResult.failure(ResultCode.UNAVAILABLE,
                                       "no active simulated camera, arm or base among the deployment's devices")
        cams = [c for c in cams if c.world is world]
        if not cams:
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"no active sim camera in the {world.kind} world")
        frames = []
        seen: dict[str, list[str]] = {}
        for cam in cams:
            frame = cam.read()
            frames.append(frame)
            seen[cam.name] = sorted(world.visible_objects(cam.config.camera))
        ctx.resources["sim_mujoco.last_frames"] = frames
        visible = sorted({o for names in seen.values() for o in names})
        data: dict[str, Any] = {"visible_objects": visible, "by_camera": seen, "target": target,
                                "frames": [self._frame_info(f, frames_dir) for f in frames],
                                "sim_time": round(world.time, 3)}
        where = ""
        if world.kind == "home" and base is not None:
            st = base.status()
            data["location"] = st.location
            where = f" at the {st.location}" if st.location else ""
        if not target:
            listing = ", ".join(visible) if visible else "no known objects"
            return SkillResult.success(f"I can see{where}: {listing}", **data)
        wanted = self._objects_for(world, target)
        if wanted:
            hit = [o for o in wanted if o in visible]
            data["target_visible"] = bool(hit)
            if hit:
                return SkillResult.success(f"the {target} is visible{where}", **data)
            return SkillResult.success(f"the {target} is not visible{where}", **data)
        if world.kind == "home" and base is not None:
            data["at_target"] = data.get("location") == target.lower().replace(" ", "_")
        listing = ", ".join(visible) if visible else "no known objects"
        return SkillResult.success(f"looking at the {target}{where}: I can see {listing}", **data)

    @staticmethod
    def _is_home_name(world: "SimWorld", target: str) -> bool:
        key = target.lower().replace(" ", "_")
        scene = world.scene
        names = {o.name for o in scene.objects} | {o.kind for o in scene.objects}
        names |= {p.name for p in getattr(scene, "places", ())} | {f.name for f in getattr(scene, "furniture", ())}
        return key in names or key.rstrip("s") in names

    @staticmethod
    def _objects_for(world: "SimWorld", target: str) -> list[str]:
        from .scene import KIND_ALIASES

        key = target.lower().replace(" ", "_")
        key = KIND_ALIASES.get(key, key)
        return [o.name for o in world.scene.objects if key in (o.name, o.kind) or key.rstrip("s") == o.kind]

    @staticmethod
    def _frame_info(frame: Any, frames_dir: Optional[str]) -> dict[str, Any]:
        info: dict[str, Any] = {"camera": frame.camera, "seq": frame.seq, "sim_time": round(frame.sim_time or 0.0, 3),
                                "shape": list(frame.shape)}
        if frames_dir:
            from .render import write_png

            os.makedirs(frames_dir, exist_ok=True)
            path = os.path.join(frames_dir, f"{frame.camera}_{frame.seq:05d}.png")
            write_png(path, frame.image)
            info["path"] = path
        return info
