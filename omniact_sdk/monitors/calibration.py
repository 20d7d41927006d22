"""Static scene calibration for the pixel tier: where the places (tray,
basket, table, ...) appear in each fixed camera, where a held object appears
in a wrist camera, and the nominal colour of each known object class.

This is what an integrator measures once when mounting cameras (or computes
from the camera model); it never changes while the robot works, and it holds
no live world state. Stored as JSON (see ``docs/executor.md``)::

    {"cameras": {"front": {"role": "fixed",
                           "regions": {"tray": [0.2, 0.5, 0.4, 0.7]}},
                 "wrist": {"role": "wrist",
                           "regions": {"gripper": [0.3, 0.45, 0.7, 1.0]}}},
     "objects": {"pillbox": {"rgb": [242, 140, 25], "aliases": ["pills"]}}}

Regions are ``[x0, y0, x1, y1]`` fractions of the image width and height.

For depth cameras (role ``depth``: a device whose frames are ``32FC1``
metres, e.g. a RealSense's or the simulator's depth stream) the calibration
also holds the camera's geometry (pinhole ``camera_matrix`` at ``width`` x
``height`` and ``camera_to_world``, OpenCV axes: x right, y down, z forward),
and ``places`` gives each place's volume in the world frame, so a change in
depth can be placed in 3-D, whatever the object's colour::

    "front_depth": {"role": "depth", "geometry": {"width": 320, "height": 240,
        "camera_matrix": [[257, 0, 160], [0, 257, 120], [0, 0, 1]],
        "camera_to_world": [[...4 rows...]]}},
    "places": {"basket": {"min": [0.26, 0.21, 0.0], "max": [0.58, 0.47, 0.17]}}
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_serializer, model_validator

__all__ = ["CameraCalibration", "CameraGeometry", "ObjectAppearance", "PlaceVolume", "SceneCalibration"]


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Row3 = tuple[float, float, float]
Row4 = tuple[float, float, float, float]


class CameraGeometry(_Closed):
    """A calibrated pinhole camera: intrinsics at ``width`` x ``height`` and its pose in the world."""

    width: int = Field(gt=0)
    height: int = Field(gt=0)
    camera_matrix: tuple[Row3, Row3, Row3]
    camera_to_world: tuple[Row4, Row4, Row4, Row4] = Field(description="4x4, OpenCV camera axes")


class PlaceVolume(_Closed):
    """An axis-aligned box in the world frame (metres) that counts as 'in' a place."""

    min: Row3
    max: Row3

    @field_validator("max")
    @classmethod
    def _above_min(cls, value: Row3, info: Any) -> Row3:
        lo = info.data.get("min")
        if lo is not None and not all(a < b for a, b in zip(lo, value)):
            raise ValueError(f"place volume: need min < max on every axis, got min {list(lo)}, max {list(value)}")
        return value


class CameraCalibration(_Closed):
    role: Literal["fixed", "wrist", "depth"] = "fixed"
    regions: dict[str, tuple[float, float, float, float]] = Field(default_factory=dict)
    geometry: Optional[CameraGeometry] = None

    @model_serializer(mode="wrap")
    def _no_empty_geometry(self, handler: Any) -> Any:
        # Colour cameras need no geometry: their JSON stays as it was before depth cameras existed.
        data = handler(self)
        if isinstance(data, dict) and data.get("geometry") is None:
            data.pop("geometry", None)
        return data

    @model_validator(mode="after")
    def _depth_has_geometry(self) -> "CameraCalibration":
        if self.role == "depth" and self.geometry is None:
            raise ValueError("a depth camera needs its geometry (camera_matrix, camera_to_world)")
        return self

    @field_validator("regions")
    @classmethod
    def _ordered(cls, value: dict[str, tuple[float, float, float, float]]) -> dict[str, tuple[float, float, float, float]]:
        for name, (x0, y0, x1, y1) in value.items():
            if not (0.0 <= x0 < x1 <= 1.0 and 0.0 <= y0 < y1 <= 1.0):
                raise ValueError(f"region {name!r}: need 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1, "
                                 f"got {[x0, y0, x1, y1]}")
        return value

    def pixels(self, region: str, width: int, height: int) -> Optional[tuple[int, int, int, int]]:
        box = self.regions.get(region)
        if box is None:
            return None
        x0, y0, x1, y1 = box
        return (int(x0 * width), int(y0 * height), max(int(x0 * width) + 1, int(round(x1 * width))),
                max(int(y0 * height) + 1, int(round(y1 * height))))


class ObjectAppearance(_Closed):
    rgb: tuple[int, int, int] = Field(description="nominal colour, 0-255")
    aliases: tuple[str, ...] = ()


class SceneCalibration(_Closed):
    cameras: dict[str, CameraCalibration] = Field(default_factory=dict)
    objects: dict[str, ObjectAppearance] = Field(default_factory=dict)
    places: dict[str, PlaceVolume] = Field(default_factory=dict)

    def depth_cameras(self) -> list[str]:
        return [n for n, c in self.cameras.items() if c.role == "depth"]

    def fixed_cameras(self) -> list[str]:
        return [n for n, c in self.cameras.items() if c.role == "fixed"]

    def wrist_cameras(self) -> list[str]:
        return [n for n, c in self.cameras.items() if c.role == "wrist"]

    def region_name(self, name: str) -> str:
        """A place as the calibration spells it ('the Basket' -> 'basket')."""
        key = name.strip().lower().replace(" ", "_")
        return key[4:] if key.startswith("the_") else key

    def appearance(self, item: str) -> Optional[ObjectAppearance]:
        key = self.region_name(item)
        keys = {key} | ({key[:-1]} if key.endswith("s") else set()) | ({key[:-2]} if key.endswith("es") else set())
        for name, app in self.objects.items():
            if keys & {name, *app.aliases}:
                return app
        return None

    @classmethod
    def load(cls, source: Union[str, Path, dict]) -> "SceneCalibration":
        """From a dict, a JSON file path or JSON text."""
        if isinstance(source, dict):
            return cls.model_validate(source)
        text = str(source)
        if not text.lstrip().startswith("{"):
            p = Path(text).expanduser()
            try:
                text = p.read_text(encoding="utf-8")
            except OSError as exc:
                raise ValueError(f"cannot read the scene calibration {p}: {exc}") from None
        return cls.model_validate(json.loads(text))
