"""Small geometric value types used by the HAL interfaces."""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field, model_validator


class Pose(BaseModel):
    """A tool pose in the robot base frame: position in metres and an axis-angle
    rotation vector in radians (the UR convention ``[x, y, z, rx, ry, rz]``)."""

    model_config = ConfigDict(frozen=True, allow_inf_nan=False)

    x: float
    y: float
    z: float
    rx: float = 0.0
    ry: float = 0.0
    rz: float = 0.0

    def as_list(self) -> list[float]:
        return [self.x, self.y, self.z, self.rx, self.ry, self.rz]

    @classmethod
    def from_list(cls, values: "list[float] | tuple[float, ...]") -> "Pose":
        if len(values) != 6:
            raise ValueError(f"a pose has 6 values [x, y, z, rx, ry, rz], got {len(values)}")
        return cls(**dict(zip(("x", "y", "z", "rx", "ry", "rz"), map(float, values))))

    def distance_to(self, other: "Pose") -> float:
        return math.dist((self.x, self.y, self.z), (other.x, other.y, other.z))


class Pose2D(BaseModel):
    """A planar pose on a map: metres and radians."""

    model_config = ConfigDict(frozen=True, allow_inf_nan=False)

    x: float
    y: float
    theta: float = 0.0

    def distance_to(self, other: "Pose2D") -> float:
        return math.hypot(self.x - other.x, self.y - other.y)


class Box(BaseModel):
    """An axis-aligned box in metres, e.g. an arm's allowed workspace."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    min: tuple[float, float, float] = Field(default=(-1.0, -1.0, -0.1))
    max: tuple[float, float, float] = Field(default=(1.0, 1.0, 1.2))

    @model_validator(mode="after")
    def _ordered(self) -> "Box":
        for axis, lo, hi in zip("xyz", self.min, self.max):
            if lo >= hi:
                raise ValueError(f"workspace {axis}: min {lo} must be below max {hi}")
        return self

    def contains(self, x: float, y: float, z: float) -> bool:
        return all(lo <= v <= hi for v, lo, hi in zip((x, y, z), self.min, self.max))

    def why_outside(self, x: float, y: float, z: float) -> str:
        out = [
            f"{axis}={v:.3f} not in [{lo}, {hi}]"
            for axis, v, lo, hi in zip("xyz", (x, y, z), self.min, self.max)
            if not lo <= v <= hi
        ]
        return "; ".join(out)
