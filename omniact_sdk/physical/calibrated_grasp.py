"""The camera-and-calibration grasp for a real arm: find the item with the
configured detector in a fixed camera, turn its pixel into a point in the
arm's base frame through the hand-eye calibration, pick it there from above
(approach, descend, close, lift) and put it down at a named place's pose.

``[settings.calibrated_grasp]``::

    camera = "front"                       # a Camera device looking at the workspace
    intrinsics = { fx = 600.0, fy = 600.0, cx = 320.0, cy = 240.0 }
    camera_to_base = [[1, 0, 0, 0.5], [0, -1, 0, 0.0], [0, 0, -1, 1.0], [0, 0, 0, 1]]  # 4x4, metres
    surface_z = 0.0                        # height of the detected points when the detector gives no depth
    grasp_z = 0.02                         # tool height at the grasp
    approach_height = 0.12                 # above the grasp and place points
    lift_height = 0.20                     # carry height
    places = { tray = { x = 0.5, y = -0.3, z = 0.05 }, basket = { x = 0.5, y = 0.3, z = 0.08, radius = 0.12 } }

With ``camera_to_base`` from an eye-to-hand calibration (for example
OpenCV's ``calibrateHandEye``), the only scene knowledge is the place table.
"""

from __future__ import annotations

import math
from typing import Optional

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..actions import ResultCode, SkillResult
from ..config import section
from ..hal import Arm, Camera, Gripper, Pose, SafetyLimitError
from ..skills import SkillContext
from .detection import Detection
from .get_observation import target_key
from .pick_and_place import PickAndPlaceParams
from .settings import physical_settings
from .strategies import GraspStrategy, strategy_book

__all__ = ["CalibratedGrasp", "CalibratedGraspSettings", "CameraIntrinsics", "Place"]

Matrix = tuple[tuple[float, float, float, float], ...]


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CameraIntrinsics(_Closed):
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    cx: float
    cy: float


class Place(_Closed):
    """A named place the arm puts things at: the release point, and how far
    from it a detected item still counts as being there."""

    x: float
    y: float
    z: float
    radius: float = Field(default=0.15, gt=0)


class CalibratedGraspSettings(_Closed):
    camera: str = Field(min_length=1)
    intrinsics: CameraIntrinsics
    camera_to_base: Matrix = Field(description="4x4 homogeneous transform, camera frame -> arm base frame")
    surface_z: float = 0.0
    grasp_z: float = 0.02
    approach_height: float = Field(default=0.12, gt=0)
    lift_height: float = Field(default=0.20, gt=0)
    tool_rotation: tuple[float, float, float] = Field(default=(math.pi, 0.0, 0.0),
                                                      description="rx, ry, rz: the tool pointing down")
    grip_force: Optional[float] = None
    places: dict[str, Place] = Field(min_length=1)

    @field_validator("camera_to_base")
    @classmethod
    def _rigid(cls, m: Matrix) -> Matrix:
        if len(m) != 4 or any(len(row) != 4 for row in m) or tuple(m[3]) != (0, 0, 0, 1):
            raise ValueError("camera_to_base must be a 4x4 homogeneous matrix whose last row is [0, 0, 0, 1]")
        rot = [row[:3] for row in m[:3]]
        for i in range(3):
            for j in range(3):
                dot = sum(rot[k][i] * rot[k][j] for k in range(3))
                if abs(dot - (1.0 if i == j else 0.0)) > 1e-3:
                    raise ValueError("camera_to_base: the rotation part is not orthonormal")
        return m

    def to_base(self, det: Detection) -> tuple[float, float, float]:
        """The detection as a point in the arm's base frame: its 3-D position if
        the detector knows depth, else where the pixel's ray meets ``surface_z``."""
        m = self.camera_to_base
        if det.position is not None:
            p = det.position
            return tuple(m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2] + m[i][3] for i in range(3))  # type: ignore[return-value]
        k = self.intrinsics
        ray = ((det.pixel[0] - k.cx) / k.fx, (det.pixel[1] - k.cy) / k.fy, 1.0)
        d = [sum(m[i][j] * ray[j] for j in range(3)) for i in range(3)]
        o = [m[i][3] for i in range(3)]
        if abs(d[2]) < 1e-9:
            raise ValueError("the camera's ray runs parallel to the surface")
        s = (self.surface_z - o[2]) / d[2]
        if s <= 0:
            raise ValueError("the surface is behind the camera")
        return (o[0] + s * d[0], o[1] + s * d[1], self.surface_z)


class _Cancelled(Exception):
    pass


class CalibratedGrasp(GraspStrategy):
    """Any arm and gripper, with a camera, a detector and a calibration."""

    name = "calibrated_grasp"

    def accepts(self, arm: Arm, gripper: Gripper) -> bool:
        return True

    def pick_and_place(self, arm: Arm, gripper: Gripper, params: PickAndPlaceParams,
                       ctx: SkillContext) -> SkillResult:
        if not ctx.settings.get("calibrated_grasp"):
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"pick_and_place with {arm.name!r} needs a camera "
                                       "calibration: set [settings.calibrated_grasp] (camera, intrinsics, "
                                       "camera_to_base, places) and [settings.skills] detector")
        cfg = section(ctx.settings, "calibrated_grasp", CalibratedGraspSettings)
        skills = physical_settings(ctx)
        target = cfg.places.get(target_key(params.target))
        known = ", ".join(cfg.places)
        if target is None:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"unknown target {params.target!r}; places: {known}")
        source = cfg.places.get(target_key(params.source)) if params.source.strip() else None
        if params.source.strip() and source is None:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"unknown source {params.source!r}; places: {known}")
        try:
            camera = ctx.device(cfg.camera, Camera)
            detector = strategy_book(ctx).detector(skills.detector, skills.detector_options)
        except (LookupError, TypeError, ValueError) as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        ctx.progress(0.0, "start")
        item = target_key(params.item_name)
        seen = [d for d in detector.detect(camera.read(), camera) if item in (target_key(d.label), target_key(d.kind))
                or item.rstrip("s") in (target_key(d.label), target_key(d.kind))]
        if not seen:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"no {params.item_name} seen by camera {cfg.camera!r}")
        det = max(seen, key=lambda d: (d.score, d.pixels))
        try:
            x, y, _ = cfg.to_base(det)
        except ValueError as exc:
            return SkillResult.failure(ResultCode.FAILED, f"cannot locate the {det.label}: {exc}")
        if source is not None and math.hypot(x - source.x, y - source.y) > source.radius:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"{det.label} not found on the {params.source}",
                                       item=det.label, seen_at=[round(x, 3), round(y, 3)])
        try:
            self._run(arm, gripper, cfg, ctx, (x, y), target)
        except _Cancelled:
            arm.stop()
            gripper.stop()
            return SkillResult.failure(ResultCode.CANCELLED, f"pick_and_place of {params.item_name} cancelled")
        except _GraspMissed:
            return SkillResult.failure(ResultCode.FAILED, f"grasp failed: the gripper closed on nothing where "
                                                          f"the {det.label} was seen", item=det.label)
        except SafetyLimitError as exc:
            arm.stop()
            return SkillResult.failure(ResultCode.REJECTED, f"unreachable: {exc}", item=det.label)
        ctx.progress(1.0, "done")
        return SkillResult.success(f"placed the {det.label} on the {params.target}", item=det.label,
                                   picked_at=[round(x, 3), round(y, 3)], target=params.target)

    def _run(self, arm: Arm, gripper: Gripper, cfg: CalibratedGraspSettings, ctx: SkillContext,
             at: tuple[float, float], place: Place) -> None:
        rx, ry, rz = cfg.tool_rotation

        def pose(x: float, y: float, z: float) -> Pose:
            return Pose(x=x, y=y, z=z, rx=rx, ry=ry, rz=rz)

        def step(name: str, fraction: float) -> None:
            if ctx.cancel.cancelled:
                raise _Cancelled()
            ctx.progress(fraction, name)

        x, y = at
        step("approach", 0.05)
        gripper.open()
        arm.move_linear(pose(x, y, cfg.grasp_z + cfg.approach_height))
        step("descend", 0.2)
        arm.move_linear(pose(x, y, cfg.grasp_z))
        step("grasp", 0.35)
        gripper.close(force=cfg.grip_force)
        state = gripper.get_state()
        holding = state.holding if state.holding is not None else state.width > 0.002
        if not holding:
            arm.move_linear(pose(x, y, cfg.grasp_z + cfg.approach_height))
            gripper.open()
            raise _GraspMissed()
        step("lift", 0.45)
        carry = max(cfg.lift_height, place.z + cfg.approach_height)
        arm.move_linear(pose(x, y, carry))
        step("carry", 0.55)
        arm.move_linear(pose(place.x, place.y, carry))
        step("place", 0.75)
        arm.move_linear(pose(place.x, place.y, place.z))
        step("release", 0.85)
        gripper.open()
        step("retreat", 0.92)
        arm.move_linear(pose(place.x, place.y, carry))


class _GraspMissed(Exception):
    pass


