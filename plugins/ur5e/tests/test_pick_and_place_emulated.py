"""pick_and_place end to end on ``ur5e.arm`` + ``ur5e.robotiq_2f85`` through the
real ur_rtde client and the URCap socket, against the emulator running the
MuJoCo desk (``omniact-ursim --world tabletop``): the core's hardware-agnostic
skill with the ``calibrated_grasp`` strategy.

The camera: the emulator is another process, so the fixed "front" camera is a
render of the same seeded scene built here; nothing moves before the grasp, so
it shows what the desk's camera would. Its calibration (intrinsics and
camera_to_base) comes from the MuJoCo camera model, turned into the UR
controller's base frame (x and y negated, see ``omniact_ur5e.ursim.mujoco_world``).
"""

from __future__ import annotations

import os

import pytest

pytest.importorskip("rtde_control")
pytest.importorskip("omniact_sim_mujoco")
os.environ.setdefault("MUJOCO_GL", "egl")
pytestmark = pytest.mark.sim


def test_pick_and_place_over_ur_rtde_and_the_urcap_socket(make_ursim, make_plugin_host, desk):
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.actions import ResultCode
    from omniact_sdk.physical import PickAndPlace, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillContext

    from omniact_ur5e.ursim.mujoco_world import desk_devices

    sim = make_ursim("--world", "tabletop", "--seed", str(desk.seed))
    world = SimWorld.tabletop(desk.seed)
    devices = desk_devices(sim, world, cameras=("front",), width=desk.width, height=desk.height,
                           default_tcp_speed=0.25, tcp_acceleration=1.5)
    try:
        for dev in devices.values():
            dev.configure()
            dev.activate()
        ctx = SkillContext(devices=devices,
                           settings={"skills": {"detector": "color", "detector_options": {"colors": desk.colors, "tolerance": 50},
                                                "pick_and_place": "calibrated_grasp"},
                                     "calibrated_grasp": desk.calibration(world)},
                           resources={STRATEGY_BOOK: StrategyBook.from_host(make_plugin_host())})
        skill = PickAndPlace()
        result = skill.execute(skill.Params(item_name="cup", source="table", target="basket"), ctx)
        state = sim.state()
        where = {it["name"]: it["where"] for it in state["items"]}
        assert result.code is ResultCode.OK, (result, state["log"], state["gripper"])
        assert where["cup"] == "basket", (where, state["log"])
        assert state["protective_stops"] == 0
    finally:
        for dev in devices.values():
            dev.shutdown()
        world.close()
