"""The physical skills on the simulator: ``pick_and_place``, ``navigate_to``
and ``get_observation`` (paper Tables ur5e-actions / keenon-actions).

They reach the world through the deployment's devices: the first
:class:`SimArm` / :class:`SimGripper` / :class:`SimBase` / :class:`SimCamera`
in ``ctx.devices`` (or the ones named in ``[settings.sim_mujoco]``). Each run
drives the world itself, checks ``ctx.cancel`` every control tick and reports
progress; cancelling stops the devices and returns CANCELLED.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, Optional, TypeVar

from pydantic import BaseModel, ConfigDict, Field

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.config import section
from omniact_sdk.skills import Skill, SkillContext, SkillParams

if TYPE_CHECKING:
    from .drivers import SimCamera
    from .world import SimWorld

__all__ = ["GetObservation", "NavigateTo", "PickAndPlace", "SimSkillSettings"]

D = TypeVar("D")


class SimSkillSettings(BaseModel):
    """``[settings.sim_mujoco]``: which devices the skills use ('' = the first of its kind)."""

    model_config = ConfigDict(extra="forbid")

    arm: str = ""
    gripper: str = ""
    base: str = ""
    cameras: list[str] = Field(default_factory=list, description="cameras get_observation reads ([] = all sim cameras of the world)")
    frames_dir: Optional[str] = Field(default=None, description="if set, get_observation writes its frames here as PNG")


def _settings(ctx: SkillContext) -> SimSkillSettings:
    return section(ctx.settings, "sim_mujoco", SimSkillSettings)


def _device(ctx: SkillContext, kind: type[D], name: str, what: str) -> D:
    if name:
        return ctx.device(name, kind)
    found = ctx.devices_of(kind)
    if not found:
        raise LookupError(f"no simulated {what} among the deployment's devices "
                          f"(add a device with driver = \"sim_mujoco.{what}\")")
    return next(iter(found.values()))


def _unavailable(exc: Exception) -> SkillResult:
    return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))


# -- pick_and_place ---------------------------------------------------------------


class PickAndPlaceParams(SkillParams):
    # The arm reaches the desk's containers only: a planner must not send it to the sofa.
    item_name: str = Field(min_length=1, description="object to move (name or class, e.g. pillbox, bowl, water)",
                           json_schema_extra={"vocabulary": ["objects"]})
    source: str = Field(default="", description="where it is now: tray, basket or table ('' = wherever it is)",
                        json_schema_extra={"vocabulary": ["containers"]})
    target: str = Field(min_length=1, description="where to put it: tray, basket or table",
                        json_schema_extra={"vocabulary": ["containers"]})


class PickAndPlace(Skill):
    """Move a supported visible object in the UR5e workspace (scripted expert:
    approach, grasp, lift, carry, place). Fails honestly when the grasp misses
    or the object slips."""

    name = "pick_and_place"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    agent = "ur5e_arm"
    Params = PickAndPlaceParams
    examples = (
        'put the cup in the basket',
        'move the book to the tray',
        'take the bottle off the tray and put it on the table',
        'place the sponge on the tray',
        'could you drop the pillbox into the basket',
        'put it back on the table',
        'chuck the bottle in the basket',
        'the book goes on the tray',
        'I need the pills on the table',
        'pick up the mug and set it on the tray',
        'tidy the bowls into the basket',
        'stick the sponge in the basket',
        'get the book out of the basket and onto the table',
        'bring the bottle over to the tray',
        'grab the cup and put it on the table',
    )
    sentences = (
        "(put|place|move) [the] {item_name} (from|off|out of) [the] {source} (in|into|onto|on|to) [the] {target}",
        "(pick up|take|grab|get) [the] {item_name} (from|off|out of) [the] {source} and (put|place|drop|move) "
        "(it|them) (in|into|onto|on|to) [the] {target}",
        "(put|place|move) [the] {item_name} (in|into|onto|on|to) [the] {target} (from|off) [the] {source}",
        "(put|place|move|drop) [the] {item_name} (in|into|onto|on|to) [the] {target}",
        "(pick up|take|grab) [the] {item_name} and (put|place|drop) (it|them) (in|into|onto|on|to) [the] {target}",
        "(tidy|clear) [the] {item_name} (in|into|onto|to) [the] {target}",
    )

    def execute(self, params: PickAndPlaceParams, ctx: SkillContext) -> SkillResult:
        from .drivers import SimArm, SimGripper
        from .expert import PickAndPlaceRun
        from .tabletop import container_of

        try:
            cfg = _settings(ctx)
            arm = _device(ctx, SimArm, cfg.arm, "arm")
            gripper = _device(ctx, SimGripper, cfg.gripper, "gripper")
            world = arm.world
        except (LookupError, TypeError, ConnectionError) as exc:
            return _unavailable(exc)
        if gripper.world is not world:
            return _unavailable(LookupError(f"arm {arm.name!r} and gripper {gripper.name!r} are in different worlds"))
        if not (arm.is_active and gripper.is_active):
            return _unavailable(RuntimeError(f"arm {arm.name!r} and gripper {gripper.name!r} must be active"))
        source = params.source
        if not source.strip():
            from .expert import resolve_item

            obj = resolve_item(world, params.item_name)
            source = container_of(world, obj) if obj else "table"
        run = PickAndPlaceRun(world, arm, gripper, params.item_name, source, params.target,
                              cancel=ctx.cancel, progress=ctx.progress, skill=self.name)
        return run.run()


# -- navigate_to ---------------------------------------------------------------------


class NavigateToParams(SkillParams):
    target_location: str = Field(min_length=1, description="a named place: entrance, living_room, sofa, "
                                                           "corner_area, kitchen, manipulation_station")
    with_item: str = Field(default="none", description="item carried on the tray; 'none'")


class NavigateTo(Skill):
    """Drive the wheeled robot to a named place in the home (A* on the 2-D
    map, waypoint following; stops and reports when the way is blocked)."""

    name = "navigate_to"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    agent = "keenon_robot"
    Params = NavigateToParams
    examples = (
        'go to the kitchen',
        'head over to the living room',
        'drive to the front door',
        'come back to the station',
        'go to the couch',
        'roll over to the corner',
        'take yourself to the entrance',
        'move to the kitchen please',
        'return to the living room',
        'go back to the manipulation station',
        'make your way to the sofa',
        'wait by the front door',
        'stay in the kitchen',
    )
    sentences = (
        "(go|move|navigate|drive|head) [over] to [the] {target_location} [area]",
        "(go|come) (in|into) [the] {target_location}",
        "(visit|reach) [the] {target_location} [area]",
        "(return|come back) to [the] {target_location}",
    )

    def execute(self, params: NavigateToParams, ctx: SkillContext) -> SkillResult:
        from omniact_sdk.hal import NavStatus, SafetyLimitError

        from .drivers import SimBase

        try:
            base = _device(ctx, SimBase, _settings(ctx).base, "base")
            world = base.world
        except (LookupError, TypeError, ConnectionError) as exc:
            return _unavailable(exc)
        if not base.is_active:
            return _unavailable(RuntimeError(f"base {base.name!r} must be active"))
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
            world.phase("start", skill=self.name, item=place)
            ctx.progress(0.0, "start")
            state = base.go_to(place, wait=False)
            if state.status is NavStatus.BLOCKED:
                return SkillResult.failure(ResultCode.FAILED, f"navigation blocked: {state.message}", location=place,
                                           status=state.status.value)
            from .navigation import path_length

            p = rig.pose2d()
            total = max(path_length([(p.x, p.y)] + list(rig.waypoints)), 1e-3)
            world.phase("navigate", skill=self.name, item=place)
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
                world.phase("arrive", skill=self.name, item=place)
                ctx.progress(1.0, "arrived")
                return SkillResult.success(f"arrived at the {place}", **data)
            return SkillResult.failure(ResultCode.FAILED, f"navigation blocked: {st.message}", **data)


# -- get_observation -------------------------------------------------------------------


class GetObservationParams(SkillParams):
    target: str = Field(default="", description="object, furniture or place to check; '' = the current view",
                        json_schema_extra={"vocabulary": ["objects", "furniture", "containers", "places"]})


class GetObservation(Skill):
    """Take fresh camera frames and say which objects are visible (and whether
    the target is). The simulated detector counts the target's pixels in a
    segmentation render of the same camera: occlusion and field of view decide."""

    name = "get_observation"
    action_type = ActionType.SENSE
    domain = Domain.PHYSICAL
    Params = GetObservationParams
    examples = (
        'is the umbrella still there',
        'check whether the remote is on the sofa',
        'look for the book',
        'can you see the cup',
        'where is the remote',
        'is the book on the coffee table',
        'have a look at the tray',
        'what do you see',
        'look around',
        'is the cup on the kitchen counter',
        'check if the umbrella is in its stand',
        'find the remote control',
        'see if the bottle is on the tray',
        'where did the sponge go',
        'is there a cup in the kitchen',
        'go check on the plant',
    )
    sentences = (
        "check (whether|if) [the] {target} is [still] (there|here|present|in place)",
        # "... is on the sofa": the place was reached by the previous step; the object is what to look for
        "(check|see|look) (whether|if) [the] {target} is [still] (on|in|at|under|near|by|next to) [the] "
        "(sofa|couch|armchair|table|coffee table|dining table|counter|kitchen counter|shelf|shoe rack|floor|"
        "desk|tray|basket|umbrella stand|plant)",
        "(see|look) (whether|if) [the] {target} is [still] (there|here)",
        "(check|look at|inspect|look for) [the] {target}",
        "is [the] {target} [still] there",
        "(take a look|look around|what do you see)",
    )

    def execute(self, params: GetObservationParams, ctx: SkillContext) -> SkillResult:
        from .drivers import SimArm, SimBase, SimCamera

        cfg = _settings(ctx)
        cams: list["SimCamera"] = ([ctx.device(n, SimCamera) for n in cfg.cameras] if cfg.cameras
                                   else [c for c in ctx.devices_of(SimCamera).values() if c.is_active])
        base = next(iter(ctx.devices_of(SimBase).values()), None) if not cfg.base else ctx.device(cfg.base, SimBase)
        arm = next(iter(ctx.devices_of(SimArm).values()), None) if not cfg.arm else ctx.device(cfg.arm, SimArm)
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
            return _unavailable(LookupError("no active simulated camera, arm or base among the deployment's devices"))
        cams = [c for c in cams if c.world is world]
        if not cams:
            return _unavailable(LookupError(f"no active sim camera in the {world.kind} world"))
        frames = []
        seen: dict[str, list[str]] = {}
        for cam in cams:
            frame = cam.read()
            frames.append(frame)
            seen[cam.name] = sorted(world.visible_objects(cam.config.camera))
        ctx.resources["sim_mujoco.last_frames"] = frames
        visible = sorted({o for names in seen.values() for o in names})
        data: dict[str, Any] = {"visible_objects": visible, "by_camera": seen, "target": target,
                                "frames": [self._frame_info(f, cfg.frames_dir) for f in frames],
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
        out = [o.name for o in world.scene.objects if key in (o.name, o.kind) or key.rstrip("s") == o.kind]
        return out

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

