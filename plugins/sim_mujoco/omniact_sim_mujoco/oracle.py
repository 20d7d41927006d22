"""The evaluation-only oracle: true world state read straight from the
simulator. Benchmarks and tests score outcomes with it; monitors and planners
must never see it (they get camera frames and result codes)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

from pydantic import BaseModel, ConfigDict, Field

from .perturb import PerturbationEvent

if TYPE_CHECKING:
    from .world import SimWorld

__all__ = ["BaseTruth", "GripperTruth", "ObjectTruth", "OracleState", "read_oracle"]


class ObjectTruth(BaseModel):
    model_config = ConfigDict(extra="forbid")

    kind: str
    position: tuple[float, float, float]
    location: str = Field(description="container / furniture / place it is in or on, 'held', 'floor' or 'removed'")
    held: bool = False


class GripperTruth(BaseModel):
    model_config = ConfigDict(extra="forbid")

    width: float
    holding: Optional[str] = None


class BaseTruth(BaseModel):
    model_config = ConfigDict(extra="forbid")

    x: float
    y: float
    theta: float
    room: Optional[str] = None
    place: Optional[str] = None
    status: str = "idle"


class OracleState(BaseModel):
    model_config = ConfigDict(extra="forbid")

    scene: str
    sim_time: float
    objects: dict[str, ObjectTruth]
    gripper: Optional[GripperTruth] = None
    base: Optional[BaseTruth] = None
    perturbations: list[PerturbationEvent] = Field(default_factory=list)

    def location(self, name: str) -> str:
        return self.objects[name].location


def read_oracle(world: "SimWorld") -> OracleState:
    """The true state, from what the scene's world says about itself."""
    gripper = world.gripper_truth()
    held = gripper.holding if gripper is not None else None
    where = {n: world.where(n) for n in world.object_names()}
    objects: dict[str, ObjectTruth] = {}
    for spec in world.scene.objects:
        pos, _ = world.object_pose(spec.name)
        is_held = held == spec.name and world.gripper.lifted(spec.name)
        objects[spec.name] = ObjectTruth(kind=spec.kind, position=tuple(round(float(v), 4) for v in pos),
                                         location="held" if is_held else where[spec.name], held=is_held)
    return OracleState(scene=world.kind, sim_time=round(world.time, 4), objects=objects, gripper=gripper,
                       base=world.base_truth(), perturbations=list(world.perturbations.events))
