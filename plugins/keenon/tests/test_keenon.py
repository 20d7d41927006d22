"""The Keenon driver against a loopback bridge speaking protocol v1: the HAL
mobile-base contract, map checks at configure, and bridge failures."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import DeviceNotConnectedError, NavStatus, Pose2D
from omniact_sdk.testing.hal_contract import MobileBaseContract

from omniact_keenon.base import KeenonBase, KeenonConfig

sys.path.insert(0, str(Path(__file__).parent))
from fake_bridge import FakeBridge, FakeRobot  # noqa: E402

MAP = {"dock": (0.0, 0.0), "entrance": (3.0, 1.0), "living_room": (-2.0, 2.5), "kitchen": (1.0, -3.0)}
LOCATIONS = {n: Pose2D(x=x, y=y) for n, (x, y) in MAP.items()}


@pytest.fixture
def bridge():
    b = FakeBridge(FakeRobot(MAP, speed=4.0))
    yield b
    b.close()


def _config(url: str, **kw) -> KeenonConfig:
    kw.setdefault("locations", LOCATIONS)
    kw.setdefault("allowed_locations", ["entrance", "living_room", "kitchen"])
    return KeenonConfig(bridge_url=url, **kw)


class TestKeenonBase(MobileBaseContract):
    @pytest.fixture
    def make_device(self, bridge):
        return lambda: KeenonBase(_config(bridge.url), name="keenon")


def test_configure_rejects_places_missing_from_the_robot_map(bridge):
    places = dict(LOCATIONS, attic=Pose2D(x=9, y=9))
    base = KeenonBase(_config(bridge.url, locations=places, allowed_locations=None))
    with pytest.raises(ConfigError, match="not on the robot's map: attic"):
        base.configure()


def test_unreachable_bridge_is_a_connection_error():
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    base = KeenonBase(_config(f"http://127.0.0.1:{port}", timeout=0.5))
    with pytest.raises(DeviceNotConnectedError):
        base.configure()


def test_status_reports_pose_and_location(bridge):
    with KeenonBase(_config(bridge.url)) as base:
        state = base.go_to("Living Room", timeout=30)
        assert state.status is NavStatus.ARRIVED and state.location == "living_room"
        assert (state.pose.x, state.pose.y) == pytest.approx(MAP["living_room"])


def test_bad_url_is_rejected_early():
    with pytest.raises(ValueError, match="http"):
        KeenonBase(_config("ftp://robot"))


def test_plugin_registers_driver(make_plugin_host):
    assert "keenon.base" in make_plugin_host("keenon").drivers()


def test_navigate_to_runs_on_the_keenon_base_through_the_core_strategy(bridge, make_plugin_host):
    """The same navigate_to as in the simulator, by configuration alone."""
    from omniact_sdk.actions import ResultCode
    from omniact_sdk.physical import NavigateTo, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillContext

    book = StrategyBook.from_host(make_plugin_host("keenon"))
    with KeenonBase(_config(bridge.url), name="keenon") as base:
        ctx = SkillContext(devices={"keenon": base}, resources={STRATEGY_BOOK: book})
        skill = NavigateTo()
        out = skill.execute(skill.Params(target_location="living room"), ctx)
        assert out.code is ResultCode.OK, out.message
        assert out.data["location"] == "living_room" and base.status().location == "living_room"
        refused = skill.execute(skill.Params(target_location="dock"), ctx)  # on the map, not allowed
        assert refused.code is ResultCode.REJECTED
