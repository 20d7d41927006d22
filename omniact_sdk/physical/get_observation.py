"""``get_observation`` over Cameras and a detector. The core's
:class:`DetectorObservation` reads every chosen camera and runs the configured
detector; a plugin may bring its own (the simulator's segmentation render)."""

from __future__ import annotations

from typing import Any, Mapping

from pydantic import Field

from ..actions import ActionType, Domain, ResultCode, SkillResult
from ..hal import Camera
from ..skills import Skill, SkillContext, SkillParams
from .settings import physical_settings
from .strategies import ObservationStrategy, strategy_book

__all__ = ["DetectorObservation", "GetObservation", "GetObservationParams", "target_key"]


class GetObservationParams(SkillParams):
    target: str = Field(default="", description="object, furniture or place to check; '' = the current view",
                        json_schema_extra={"vocabulary": ["objects", "furniture", "containers", "places"]})


def target_key(target: str) -> str:
    """How names are compared: lower case, underscores for spaces."""
    return target.strip().lower().replace(" ", "_")


class GetObservation(Skill):
    """Take fresh camera frames and say which objects are visible (and whether
    the target is): occlusion and field of view decide."""

    name = "get_observation"
    action_type = ActionType.SENSE
    domain = Domain.PHYSICAL
    requires = (Camera,)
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
        try:
            cfg = physical_settings(ctx)
            cams: dict[str, Camera] = ({n: ctx.device(n, Camera) for n in cfg.cameras} if cfg.cameras
                                       else {n: c for n, c in ctx.devices_of(Camera).items() if c.is_active})
        except (LookupError, TypeError) as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        if not cams:
            return SkillResult.failure(ResultCode.UNAVAILABLE, "no active camera among the deployment's devices")
        try:
            strategy = strategy_book(ctx).choose(ObservationStrategy, cfg.get_observation, cams)
        except LookupError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        return strategy.observe(cams, params, ctx)


class DetectorObservation(ObservationStrategy):
    """Any camera: one fresh frame each, the ``[settings.skills] detector`` on
    each frame, the union of what it found."""

    name = "detector"

    def accepts(self, cameras: Mapping[str, Camera]) -> bool:
        return True

    def observe(self, cameras: Mapping[str, Camera], params: GetObservationParams,
                ctx: SkillContext) -> SkillResult:
        cfg = physical_settings(ctx)
        if not cfg.detector:
            return SkillResult.failure(ResultCode.UNAVAILABLE, "get_observation on these cameras needs a detector: "
                                                                "set [settings.skills] detector (e.g. \"color\")")
        try:
            detector = strategy_book(ctx).detector(cfg.detector, cfg.detector_options)
        except (LookupError, TypeError, ValueError) as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"detector {cfg.detector!r}: {exc}")
        seen: dict[str, list[str]] = {}
        frames: list[dict[str, Any]] = []
        for name, cam in cameras.items():
            if not cam.is_active:
                continue
            try:
                frame = cam.read()
            except (ConnectionError, TimeoutError) as exc:
                return SkillResult.failure(ResultCode.UNAVAILABLE, f"camera {name!r}: {exc}")
            found = detector.detect(frame, cam)
            seen[name] = sorted({d.label for d in found})
            frames.append({"camera": name, "seq": frame.seq, "shape": list(frame.shape),
                           "detections": [{"label": d.label, "pixel": [round(v, 1) for v in d.pixel],
                                           "pixels": d.pixels} for d in found]})
        if not frames:
            return SkillResult.failure(ResultCode.UNAVAILABLE, "none of the chosen cameras is active")
        visible = sorted({o for names in seen.values() for o in names})
        target = params.target.strip()
        data: dict[str, Any] = {"visible_objects": visible, "by_camera": seen, "target": target, "frames": frames}
        listing = ", ".join(visible) if visible else "no known objects"
        if not target:
            return SkillResult.success(f"I can see: {listing}", **data)
        key = target_key(target)
        known = {target_key(label) for label in detector.labels()} | {target_key(v) for v in visible}
        if key in known or key.rstrip("s") in known:
            hit = [v for v in visible if target_key(v) in (key, key.rstrip("s"))]
            data["target_visible"] = bool(hit)
            return SkillResult.success(f"the {target} is {'visible' if hit else 'not visible'}", **data)
        return SkillResult.success(f"looking at the {target}: I can see {listing}", **data)
