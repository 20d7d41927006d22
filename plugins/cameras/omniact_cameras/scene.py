"""The monitor's scene calibration for real cameras, built from each camera's
calibration (:class:`~omniact_cameras.calibration.CameraModel`) and where the
places are in the robot's base frame: each place's volume is projected through
the camera, as the simulator projects its containers, and becomes the region
the pixel tier watches. Handed to the monitor by the ``omniact_monitor_calibration``
hook (:mod:`.plugin`).

``[settings.cameras]``::

    [settings.cameras.views.front]      # a Camera device of this deployment
    file = "front.yaml"                 # OpenCV calibration YAML, relative to this deployment file
    [settings.cameras.views.wrist]
    role = "wrist"
    regions = { gripper = [0.3, 0.45, 0.7, 1.0] }   # where a held object appears
    [settings.cameras.places]           # default: [settings.calibrated_grasp] places
    tray = { x = 0.5, y = -0.3, z = 0.05, radius = 0.12 }
    [settings.cameras.objects]
    pillbox = { rgb = [242, 140, 25], aliases = ["pills"] }

Instead of ``file`` a view may give the calibration inline (``width``,
``height``, ``camera_matrix`` or ``intrinsics``, ``distortion``,
``camera_to_base``); a RealSense without either uses its factory intrinsics
and needs only ``camera_to_base``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Mapping, Optional

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from omniact_sdk.errors import ConfigError
from omniact_sdk.monitors.calibration import CameraCalibration, ObjectAppearance, SceneCalibration

from .calibration import CameraModel, Matrix4

if TYPE_CHECKING:
    from omniact_sdk.runtime import Runtime

__all__ = ["CamerasSettings", "PlaceVolume", "ViewSettings", "camera_models", "monitor_calibration", "region"]

#: Where a held object appears in a wrist camera when the view does not say.
DEFAULT_GRIPPER_REGION = (0.3, 0.45, 0.7, 1.0)


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PlaceVolume(BaseModel):
    """A place in the base frame: a box of ``half_x`` by ``half_y`` (a tray, a
    bin) or else a disc of ``radius`` around (x, y), from ``below`` under
    ``z`` to ``above`` over it (objects stand up in it)."""

    model_config = ConfigDict(extra="ignore", frozen=True)  # the grasp's place table carries more keys

    x: float
    y: float
    z: float = 0.0
    radius: float = Field(default=0.15, gt=0)
    half_x: Optional[float] = Field(default=None, gt=0)
    half_y: Optional[float] = Field(default=None, gt=0)
    below: float = Field(default=0.05, ge=0)
    above: float = Field(default=0.09, ge=0)

    def outline(self, sides: int = 16) -> list[tuple[float, float]]:
        import math

        if self.half_x is not None or self.half_y is not None:
            hx, hy = self.half_x or self.radius, self.half_y or self.radius
            return [(self.x + sx * hx, self.y + sy * hy) for sx in (-1, 1) for sy in (-1, 1)]
        return [(self.x + self.radius * math.cos(2 * math.pi * i / sides),
                 self.y + self.radius * math.sin(2 * math.pi * i / sides)) for i in range(sides)]


class ViewSettings(_Closed):
    role: Literal["fixed", "wrist"] = "fixed"
    file: Optional[str] = Field(default=None, description="OpenCV calibration YAML (relative: to the deployment)")
    width: Optional[int] = None
    height: Optional[int] = None
    camera_matrix: Optional[tuple[tuple[float, float, float], ...]] = None
    intrinsics: Optional[dict[str, float]] = None
    distortion: tuple[float, ...] = ()
    camera_to_base: Optional[Matrix4] = Field(default=None, description="overrides the file's")
    regions: dict[str, tuple[float, float, float, float]] = Field(default_factory=dict,
                                                                  description="fixed regions; win over projected ones")

    def inline(self) -> Optional[dict[str, Any]]:
        if self.camera_matrix is None and self.intrinsics is None:
            return None
        data = self.model_dump(include={"width", "height", "camera_matrix", "intrinsics", "distortion",
                                        "camera_to_base"}, exclude_none=True)
        return data


class CamerasSettings(_Closed):
    views: dict[str, ViewSettings] = Field(default_factory=dict)
    places: Optional[dict[str, PlaceVolume]] = None
    objects: dict[str, ObjectAppearance] = Field(default_factory=dict)


def _settings(runtime: "Runtime") -> Optional[CamerasSettings]:
    raw = runtime.settings.get("cameras")
    if not raw:
        return None
    try:
        return CamerasSettings.model_validate(raw)
    except ValidationError as exc:
        from omniact_sdk.config import _format

        raise ConfigError(_format("settings.cameras", exc)) from None


def camera_models(runtime: "Runtime") -> dict[str, CameraModel]:
    """Each view's calibration at its device's resolution: from its file, inline,
    or the device's factory calibration (``camera_model()``, e.g. a RealSense)."""
    cfg = _settings(runtime)
    if cfg is None:
        return {}
    base = Path(runtime.deployment.source).expanduser().parent if runtime.deployment.source else Path.cwd()
    out: dict[str, CameraModel] = {}
    for name, view in cfg.views.items():
        key = f"settings.cameras.views.{name}"
        device = runtime.devices.get(name)
        if device is None:
            raise ConfigError(f"{key}: no device {name!r} in this deployment; devices: {', '.join(runtime.devices)}")
        try:
            if view.file:
                path = Path(view.file).expanduser()
                model = CameraModel.load(path if path.is_absolute() else base / path)
            elif view.inline() is not None:
                data = view.inline() or {}
                data.setdefault("width", getattr(device.config, "width", None))
                data.setdefault("height", getattr(device.config, "height", None))
                model = CameraModel.from_mapping(data)
            else:
                factory = getattr(device, "camera_model", None)
                model = factory() if callable(factory) else None
                if model is None:
                    if view.role == "wrist":
                        continue  # a wrist camera needs no model: its gripper region is fixed in the image
                    raise ConfigError(f"{key}: no calibration: give file = \"{name}.yaml\" (omniact calibrate "
                                      "writes it) or the intrinsics inline")
            if view.camera_to_base is not None:
                model = CameraModel.model_validate({**model.model_dump(), "camera_to_base": view.camera_to_base})
            width, height = getattr(device.config, "width", model.width), getattr(device.config, "height", model.height)
            out[name] = model.scaled(width, height)
        except (ValueError, ValidationError) as exc:
            if isinstance(exc, ConfigError):
                raise
            raise ConfigError(f"{key}: {exc}") from None
    return out


def region(model: CameraModel, place: PlaceVolume) -> Optional[tuple[float, float, float, float]]:
    """The image box (fractions) of a place's volume, or None when it is out of view."""
    pts = [(x, y, z) for x, y in place.outline() for z in (place.z - place.below, place.z + place.above)]
    px = [p for p in model.project(pts) if p is not None]
    if len(px) < len(pts) // 2:
        return None  # mostly behind the camera
    x0 = max(0.0, min(u for u, _ in px) / model.width)
    x1 = min(1.0, max(u for u, _ in px) / model.width)
    y0 = max(0.0, min(v for _, v in px) / model.height)
    y1 = min(1.0, max(v for _, v in px) / model.height)
    if x1 - x0 < 0.01 or y1 - y0 < 0.01:
        return None
    return (round(x0, 4), round(y0, 4), round(x1, 4), round(y1, 4))


def _places(runtime: "Runtime", cfg: CamerasSettings) -> dict[str, PlaceVolume]:
    if cfg.places is not None:
        return cfg.places
    table = (runtime.settings.get("calibrated_grasp") or {}).get("places") or {}
    try:
        return {n: PlaceVolume.model_validate(p) for n, p in table.items()}
    except ValidationError as exc:
        raise ConfigError(f"settings.calibrated_grasp.places: {exc}") from None


def monitor_calibration(runtime: "Runtime") -> Optional[Mapping[str, Any]]:
    """The :class:`~omniact_sdk.monitors.calibration.SceneCalibration` (as a dict)
    of this deployment's calibrated cameras; None without ``[settings.cameras]``."""
    cfg = _settings(runtime)
    if cfg is None or not cfg.views:
        return None
    models = camera_models(runtime)
    places = _places(runtime, cfg)
    cams: dict[str, CameraCalibration] = {}
    for name, view in cfg.views.items():
        regions: dict[str, tuple[float, float, float, float]] = {}
        if view.role == "wrist":
            regions["gripper"] = DEFAULT_GRIPPER_REGION
        elif name in models:
            if models[name].camera_to_base is None and places and not view.regions:
                raise ConfigError(f"settings.cameras.views.{name}: the places can only be found in this camera "
                                  "with camera_to_base (in the calibration file or here)")
            for pname, place in places.items():
                box = region(models[name], place) if models[name].camera_to_base is not None else None
                if box is not None:
                    regions[pname] = box
        regions.update(view.regions)
        try:
            cams[name] = CameraCalibration(role=view.role, regions=regions)
        except ValidationError as exc:
            raise ConfigError(f"settings.cameras.views.{name}.regions: {exc}") from None
    return SceneCalibration(cameras=cams, objects=cfg.objects).model_dump(mode="json")
