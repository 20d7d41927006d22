"""One pick_and_place in the MuJoCo desk with the Robotiq driver's protocol in
the loop: examples/deployments/sim_desk_rtu.toml, whose gripper is the real
``ur5e.robotiq_2f85_rtu`` driver talking Modbus RTU over a pty to a peer
answered by the sim gripper in the arm's world."""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim

DEPLOYMENT = Path(__file__).resolve().parents[3] / "examples" / "deployments" / "sim_desk_rtu.toml"


@pytest.fixture
def rtu_desk(tmp_path):
    """The example deployment, on a pty link and a world of this test's own."""
    pytest.importorskip("serial")
    pytest.importorskip("omniact_sim_mujoco")
    os.environ.setdefault("MUJOCO_GL", "egl")
    from omniact_sdk.config import parse_deployment
    from omniact_sim_mujoco.registry import default_registry

    world = f"desk-rtu-{uuid.uuid4().hex[:8]}"
    text = (DEPLOYMENT.read_text().replace('"/tmp/omniact-robotiq-2f85"', f'"{tmp_path / "robotiq-2f85"}"')
            .replace('world = "desk"', f'world = "{world}"'))
    yield parse_deployment(text, source=str(DEPLOYMENT))
    default_registry().discard(world)


def test_pick_and_place_runs_through_real_modbus_frames(rtu_desk):
    from omniact_sdk.runtime import Runtime
    from omniact_ur5e.robotiq import Robotiq2F85Rtu

    with Runtime(rtu_desk) as rt:
        gripper, line = rt.devices["gripper"], rt.devices["gripper_line"]
        assert isinstance(gripper, Robotiq2F85Rtu)
        world = rt.devices["arm"].world
        assert line.backend.world is world  # the peer's fingers are the arm's
        skill = rt.registry.get("pick_and_place")
        result = skill.execute(skill.Params(item_name="cup", target="basket"), rt.context())
        assert result.ok, result.message
        world.settle(0.5)
        assert world.oracle().objects["cup"].location == "basket"
        frames = list(line.peer.frames)
        writes = [f for f in frames if f[1] == 0x10]
        assert len(writes) >= 3 and line.peer.bad_frames == 0  # open, close, release went over the line
        assert any(f[7] & 0x09 == 0x09 and f[10] > 200 for f in writes)  # rACT+rGTO with rPR near closed
