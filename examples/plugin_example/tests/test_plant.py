"""How a plugin author tests a plugin with the SDK's pytest fixtures."""

from omniact_sdk.actions import ResultCode
from omniact_sdk.skills import SkillContext

import omniact_example_plant


def test_skill_registers_and_validates(make_plugin_host):
    host = make_plugin_host(plugins={"example.plant": omniact_example_plant})
    registry = host.skills()
    step = registry.validate_step({"next_step": {"action": "water_plant", "parameters": {"plant": "basil"}}})
    [call] = step.calls
    result = call.skill.execute(call.params, SkillContext(settings={"plants": {"tank_ml": 150}}))
    assert result.code is ResultCode.OK and result.data["tank_ml"] == 50


def test_unknown_plant_and_empty_tank():
    skill = omniact_example_plant.WaterPlant()
    ctx = SkillContext(settings={"plants": {"tank_ml": 50}})
    assert skill.execute(skill.Params(plant="rose"), ctx).code is ResultCode.NOT_FOUND
    assert skill.execute(skill.Params(plant="fern"), ctx).code is ResultCode.REJECTED
