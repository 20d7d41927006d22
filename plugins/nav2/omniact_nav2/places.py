"""Named places: a TOML table of poses in the map frame.

    frame_id = "map"            # optional; the frame the poses are in

    [places.entrance]
    x = 0.5                     # m
    y = 4.2                     # m
    theta = 0.0                 # rad, yaw; optional (0)

    [places]                    # or inline
    kitchen = { x = 6.2, y = 3.8, theta = 1.57 }
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Union

from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import Pose2D

__all__ = ["PlacesTable", "load_places"]


class PlacesTable(dict):
    """place name -> Pose2D, plus the frame the poses are in."""

    frame_id: str = "map"


def load_places(source: Union[str, Path, dict[str, Any]]) -> PlacesTable:
    """Read and check a places table from a TOML file (or its parsed dict)."""
    where = str(source) if not isinstance(source, dict) else "places table"
    if isinstance(source, dict):
        data = source
    else:
        path = Path(source).expanduser()
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError(f"places file {path} does not exist") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"places file {path}: {exc}") from None
    places = data.get("places")
    if not isinstance(places, dict) or not places:
        raise ConfigError(f"{where}: needs a [places] table with at least one place")
    table = PlacesTable()
    table.frame_id = str(data.get("frame_id", "map"))
    for name, p in places.items():
        if not isinstance(p, dict) or not {"x", "y"} <= set(p) or set(p) - {"x", "y", "theta"}:
            raise ConfigError(f"{where}: places.{name} must be {{x, y[, theta]}} in m and rad, got {p!r}")
        try:
            pose = Pose2D(x=float(p["x"]), y=float(p["y"]), theta=float(p.get("theta", 0.0)))
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: places.{name} has a value that is not a number: {p!r}") from None
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.theta)):
            raise ConfigError(f"{where}: places.{name} is not finite: {p!r}")
        table[str(name)] = pose
    return table
