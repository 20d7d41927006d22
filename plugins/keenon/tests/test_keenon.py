"""The Keenon driver against the reference bridge (protocol v2, real HTTP on
loopback) over a simulated robot: the HAL mobile-base contract, map and limit
checks at configure, goal ids, polling load, robot faults, a bridge that dies."""

from __future__ import annotations

import json
import socket
import time
from importlib import resources

import pytest

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import DeviceNotConnectedError, NavFault, NavStatus, Pose2D
from omniact_sdk.testing.hal_contract import MobileBaseContract

from omniact_keenon.base import KeenonBase, KeenonConfig

MAP = {"dock": (0.0, 0.0), "entrance": (3.0, 1.0), "living_room": (-2.0, 2.5), "kitchen": (1.0, -3.0)}
LOCATIONS = {n: Pose2D(x=x, y=y) for n, (x, y) in MAP.items()}


def _config(url: str, **kw) -> KeenonConfig:
    kw.setdefault("locations", LOCATIONS)
    kw.setdefault("allowed_locations", ["entrance", "living_room", "kitchen"])
    return KeenonConfig(bridge_url=url, **kw)


def _navigate(base, place: str, make_plugin_host):
    from omniact_sdk.physical import NavigateTo, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillContext

    book = StrategyBook.from_host(make_plugin_host("keenon"))
    ctx = SkillContext(devices={"keenon": base}, resources={STRATEGY_BOOK: book})
    skill = NavigateTo()
    return skill.execute(skill.Params(target_location=place), ctx)


@pytest.fixture
def keenon_map():
    return dict(MAP)


class TestKeenonBase(MobileBaseContract):
    @pytest.fixture
    def make_device(self, bridge):
        return lambda: KeenonBase(_config(bridge.url), name="keenon")


# -- configure-time checks ------------------------------------------------------------


def test_configure_rejects_places_missing_from_the_robot_map(bridge):
    places = dict(LOCATIONS, attic=Pose2D(x=9, y=9))
    base = KeenonBase(_config(bridge.url, locations=places, allowed_locations=None))
    with pytest.raises(ConfigError, match="not on the robot's map: attic"):
        base.configure()


def test_configure_rejects_a_place_whose_pose_differs_from_the_map(bridge):
    places = dict(LOCATIONS, kitchen=Pose2D(x=4.0, y=-3.0))  # the map has it at (1, -3)
    with pytest.raises(ConfigError, match="kitchen"):
        KeenonBase(_config(bridge.url, locations=places)).configure()


def test_a_speed_limit_the_bridge_cannot_enforce_is_refused(make_bridge):
    no_limits = make_bridge(speed_range=None)
    with pytest.raises(ConfigError, match="cannot enforce a speed limit"):
        KeenonBase(_config(no_limits.url)).configure()
    slow_only = make_bridge(speed_range=(0.1, 0.4))
    with pytest.raises(ConfigError, match="outside what the robot can enforce"):
        KeenonBase(_config(slow_only.url, max_speed=0.6)).configure()


def test_unreachable_bridge_is_a_connection_error():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    base = KeenonBase(_config(f"http://127.0.0.1:{port}", timeout=0.5))
    with pytest.raises(DeviceNotConnectedError):
        base.configure()


def test_bad_url_is_rejected_early():
    with pytest.raises(ValueError, match="http"):
        KeenonBase(_config("ftp://robot"))


# -- goals -------------------------------------------------------------------------------


def test_status_reports_pose_and_location(bridge):
    with KeenonBase(_config(bridge.url)) as base:
        state = base.go_to("Living Room", timeout=30)
        assert state.status is NavStatus.ARRIVED and state.location == "living_room"
        assert (state.pose.x, state.pose.y) == pytest.approx(MAP["living_room"])


def test_the_previous_goals_arrival_is_not_taken_for_the_new_goal(make_bridge):
    """The trial's bridge reports a new goal 50 ms after accepting it; the old
    driver returned "arrived at living_room" for go_to(kitchen)."""
    bridge = make_bridge(accept_delay=0.05, speed_scale=20.0)
    with KeenonBase(_config(bridge.url)) as base:
        assert base.go_to("living_room", timeout=30).location == "living_room"
        state = base.go_to("kitchen", timeout=30)
        assert state.status is NavStatus.ARRIVED and state.location == "kitchen" and state.target == "kitchen"
        assert (state.pose.x, state.pose.y) == pytest.approx(MAP["kitchen"])
        assert state.goal_id == bridge.goals[-1].id


def test_every_goal_carries_an_id_and_the_speed_limit(make_bridge):
    bridge = make_bridge(speed_scale=20.0)
    with KeenonBase(_config(bridge.url, max_speed=0.4)) as base:
        base.go_to("entrance", timeout=30)
        base.go_to("kitchen", timeout=30)
    ids = [g.id for g in bridge.goals]
    assert len(set(ids)) == 2 and all(ids)
    assert [g.max_speed for g in bridge.goals] == [0.4, 0.4]
    assert bridge.adapter.speeds == [0.4, 0.4]


def test_polling_uses_one_connection_at_the_configured_rate(make_bridge):
    """The old driver opened a TCP connection per poll, every 5 ms."""
    bridge = make_bridge(speed_scale=4.0)
    with KeenonBase(_config(bridge.url, status_interval=0.1)) as base:
        before = bridge.requests
        t0 = time.monotonic()
        base.go_to("living_room", timeout=30)
        elapsed = time.monotonic() - t0
        polls = bridge.requests - before
    assert bridge.connections == 1
    # one status request per interval at most, plus the goal post and the forced reads around it
    assert polls <= elapsed / 0.1 + 4


def test_a_result_for_another_place_is_a_mismatch(make_bridge):
    bridge = make_bridge()
    with KeenonBase(_config(bridge.url)) as base:
        base.go_to("entrance", wait=False)
        robot = bridge.adapter
        with robot.lock:  # a bridge bug: it reports our goal id driving somewhere else
            robot.map["entrance"] = MAP["kitchen"] + (0.0,)
        state = base.wait(timeout=30)
    assert state.status is NavStatus.FAILED and state.fault is NavFault.MISMATCH


@pytest.mark.parametrize("setup, fault, code", [
    (lambda r: setattr(r, "mode", "estop"), NavFault.ESTOP, ResultCode.REJECTED),
    (lambda r: setattr(r, "localized", False), NavFault.LOCALIZATION_LOST, ResultCode.UNAVAILABLE),
    (lambda r: setattr(r, "mode", "charging"), NavFault.CHARGING, ResultCode.REJECTED),
    (lambda r: setattr(r, "battery", 9.0), NavFault.BATTERY_LOW, ResultCode.REJECTED),
], ids=["estop", "localization_lost", "charging", "battery_low"])
def test_robot_faults_refuse_the_goal_with_a_clear_code(make_bridge, make_plugin_host, setup, fault, code):
    bridge = make_bridge()
    setup(bridge.adapter)
    with KeenonBase(_config(bridge.url), name="keenon") as base:
        state = base.go_to("entrance", timeout=10)
        assert state.status is NavStatus.FAILED and state.fault is fault
        out = _navigate(base, "entrance", make_plugin_host)
    assert out.code is code and out.data["fault"] == fault.value
    assert bridge.goals == [], "nothing may be sent to a robot in that state"


def test_estop_pressed_while_driving_ends_the_goal_as_rejected(make_bridge, make_plugin_host):
    bridge = make_bridge(speed_scale=2.0)
    bridge.adapter.estop_after = 1.0
    with KeenonBase(_config(bridge.url), name="keenon") as base:
        out = _navigate(base, "entrance", make_plugin_host)
    assert out.code is ResultCode.REJECTED and out.data["fault"] == "estop"


def test_a_cancel_from_the_robots_screen_is_preempted_not_ok(bridge, make_plugin_host):
    with KeenonBase(_config(bridge.url), name="keenon") as base:
        base.go_to("living_room", wait=False)
        time.sleep(0.1)
        bridge.adapter.cancel(bridge.goals[-1].id)  # someone else stopped it
        state = base.wait(timeout=10)
    assert state.status is NavStatus.CANCELLED and state.fault is NavFault.PREEMPTED


def test_unknown_place_is_refused_before_anything_moves(bridge, make_plugin_host):
    with KeenonBase(_config(bridge.url), name="keenon") as base:
        out = _navigate(base, "the moon", make_plugin_host)
    assert out.code is ResultCode.NOT_FOUND
    assert bridge.goals == [] and (bridge.adapter.x, bridge.adapter.y) == (0.0, 0.0)


def test_a_bridge_that_dies_mid_goal_gives_unavailable_and_the_robot_is_stopped_when_it_is_back(
        make_bridge, make_plugin_host):
    bridge = make_bridge(speed_scale=0.5)  # slow: the goal is still running when the bridge dies
    robot = bridge.adapter
    port = int(bridge.url.rsplit(":", 1)[1])
    with KeenonBase(_config(bridge.url, timeout=1.0, reconnect_interval=0.1), name="keenon") as base:
        import threading

        killer = threading.Timer(0.3, bridge.close)
        killer.start()
        out = _navigate(base, "living_room", make_plugin_host)
        killer.join()
        assert out.code is ResultCode.UNAVAILABLE, out.message
        assert robot.goal_state == "moving", "the robot drives on while nobody supervises it"
        revived = make_bridge(robot, port=port)  # the bridge process restarts
        deadline = time.monotonic() + 10
        while robot.goal_state == "moving" and time.monotonic() < deadline:
            time.sleep(0.05)
        assert robot.goal_state == "cancelled"
        assert revived.cancels == ["*"]
    assert out.data["target"] == "living_room"


def test_bridge_answers_match_the_published_schema(bridge):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(resources.files("omniact_keenon").joinpath("bridge_v2.schema.json").read_text())

    def check(body, name):
        jsonschema.validate(body, {**schema, "$ref": f"#/$defs/{name}"})

    check(bridge.info(), "info")
    check(bridge.places(), "places")
    check(bridge.status(), "status")
    code, accepted = bridge.new_goal({"id": "g1", "place": "entrance", "max_speed": 0.5})
    assert code == 202
    check(accepted, "goal_accepted")
    check(bridge.status(), "status")
    check(bridge.cancel("g1")[1], "cancel_answer")
    check(bridge.stop()[1], "stop_answer")
    check(bridge.new_goal({"id": "g2", "place": "attic", "max_speed": 0.5})[1], "error")
    check({"id": "g3", "place": "entrance", "max_speed": 0.5}, "goal_request")


def test_plugin_registers_driver(make_plugin_host):
    assert "keenon.base" in make_plugin_host("keenon").drivers()


def test_navigate_to_runs_on_the_keenon_base_through_the_core_strategy(bridge, make_plugin_host):
    """The same navigate_to as in the simulator, by configuration alone."""
    with KeenonBase(_config(bridge.url), name="keenon") as base:
        out = _navigate(base, "living room", make_plugin_host)
        assert out.code is ResultCode.OK, out.message
        assert out.data["location"] == "living_room" and base.status().location == "living_room"
        refused = _navigate(base, "dock", make_plugin_host)  # on the map, not allowed
        assert refused.code is ResultCode.REJECTED


def test_navigate_to_and_get_observation_run_on_a_keenon_deployment(bridge, make_plugin_host):
    """The robot's head camera is a mock here (the bridge carries no video);
    the skills are the core's, chosen by configuration alone."""
    pytest.importorskip("numpy")
    from omniact_sdk.physical import GetObservation, NavigateTo, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillContext
    from omniact_sdk.testing.mock_hal import MockCamera, MockCameraConfig

    cam = MockCamera(MockCameraConfig(width=32, height=24), name="head")
    cam.blobs["umbrella"] = (4, 4, 12, 12, (20, 20, 200))
    settings = {"skills": {"detector": "color", "detector_options": {"colors": {"umbrella": [20, 20, 200]}}}}
    with KeenonBase(_config(bridge.url), name="keenon") as base, cam:
        ctx = SkillContext(devices={"keenon": base, "head": cam}, settings=settings,
                           resources={STRATEGY_BOOK: StrategyBook.from_host(make_plugin_host("keenon"))})
        nav, obs = NavigateTo(), GetObservation()
        went = nav.execute(nav.Params(target_location="entrance"), ctx)
        seen = obs.execute(obs.Params(target="umbrella"), ctx)
    assert went.code is ResultCode.OK and went.data["location"] == "entrance"
    assert seen.code is ResultCode.OK and seen.data["target_visible"] is True


def test_a_bridge_that_hangs_mid_goal_gives_unavailable_and_the_robot_is_stopped_when_it_answers(
        make_bridge, make_plugin_host):
    import threading

    bridge = make_bridge(speed_scale=0.5)
    robot = bridge.adapter
    with KeenonBase(_config(bridge.url, timeout=0.5, reconnect_interval=0.1), name="keenon") as base:
        hang = threading.Timer(0.3, robot.answering.clear)
        hang.start()
        out = _navigate(base, "living_room", make_plugin_host)
        hang.join()
        assert out.code is ResultCode.UNAVAILABLE and "no answer" in out.message, out.message
        assert robot.goal_state == "moving"
        robot.answering.set()
        deadline = time.monotonic() + 10
        while robot.goal_state == "moving" and time.monotonic() < deadline:
            time.sleep(0.05)
        assert robot.goal_state == "cancelled" and "*" in bridge.cancels
