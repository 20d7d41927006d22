"""A complete omniact plugin in one file: one cyber skill with typed, bounded
parameters, intent templates for the offline planner, a deterministic result
code, and settings read from the deployment file."""

from __future__ import annotations

from pydantic import BaseModel, Field

from omniact_sdk import hookimpl
from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.config import section
from omniact_sdk.skills import Skill, SkillContext, SkillParams


class PlantSettings(BaseModel):
    """``[settings.plants]`` in the deployment file."""

    model_config = {"extra": "forbid"}
    plants: list[str] = ["basil", "fern"]
    tank_ml: int = Field(default=1000, ge=0)


class WaterParams(SkillParams):
    plant: str = Field(description="which plant to water", max_length=64)
    millilitres: int = Field(default=100, ge=10, le=500, description="how much water")


class WaterPlant(Skill):
    """Water one plant from the irrigation tank."""

    name = "water_plant"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = WaterParams
    sentences = (
        "water [the] {plant}",
        "give [the] {plant} {millilitres} (ml|millilitres)[ of water]",
    )
    # Exemplars for understanding by meaning: <...> marks the free-text value.
    examples = ("the <fern> looks thirsty", "give the <basil> a drink", "pour some water on the <cactus>")

    def execute(self, params: WaterParams, ctx: SkillContext) -> SkillResult:
        cfg = section(ctx.settings, "plants", PlantSettings)
        if params.plant not in cfg.plants:
            return SkillResult.failure(ResultCode.NOT_FOUND, f"no plant {params.plant!r}; known: {', '.join(cfg.plants)}")
        tank = ctx.resource("plants.tank", lambda: {"ml": cfg.tank_ml})
        if tank["ml"] < params.millilitres:
            return SkillResult.failure(ResultCode.REJECTED, "the tank is nearly empty", tank_ml=tank["ml"])
        tank["ml"] -= params.millilitres
        return SkillResult.success(f"watered the {params.plant}", plant=params.plant, tank_ml=tank["ml"])


@hookimpl
def omniact_register_skills(register):
    register(WaterPlant())
