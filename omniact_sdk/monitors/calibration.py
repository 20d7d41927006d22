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
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["CameraCalibration", "ObjectAppearance", "SceneCalibration"]


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CameraCalibration(_Closed):
    role: Literal["fixed", "wrist"] = "fixed"
    regions: dict[str, tuple[float, float, float, float]] = Field(default_factory=dict)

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
