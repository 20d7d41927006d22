"""The Nav2 driver through unmodified roslibpy against the loopback rosbridge v2
server over the MuJoCo home base: the HAL mobile-base contract, places tables,
feedback and speed limit, Nav2 outcomes, robot faults, a server that dies."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import pytest

for _needed in ("roslibpy", "websockets", "mujoco"):  # the nav2 test extra
    pytest.importorskip(_needed)

from omniact_sdk.actions import ResultCode  # noqa: E402
from omniact_sdk.errors import ConfigError  # noqa: E402
from omniact_sdk.hal import DeviceNotConnectedError, NavFault, NavStatus  # noqa: E402
from omniact_sdk.physical.navigate_to import result_code  # noqa: E402
from omniact_sdk.testing.hal_contract import MobileBaseContract  # noqa: E402

from omniact_nav2.base import Nav2Base, Nav2Config  # noqa: E402
from omniact_nav2.places import load_places  # noqa: E402

ALLOWED = ["entrance", "living_room", "kitchen", "sofa", "corner_area", "manipulation_station"]


def _places_file(tmp_path: Path, base: Any) -> Path:
    lines = ['frame_id = "map"', ""]
    for name, p in base.config.locations.items():
        lines += [f"[places.{name}]", f"x = {p.x}", f"y = {p.y}", f"theta = {p.theta}", ""]
    path = tmp_path / "places.toml"
    path.write_text("\n".join(lines))
    return path


@pytest.fixture
def places_file(tmp_path: Path, sim_base: Any) -> Path:
    return _places_file(tmp_path, sim_base)


def _config(url: str, places_file: Path, **kw: Any) -> Nav2Config:
    kw.setdefault("allowed_locations", [p for p in ALLOWED if p in load_places(places_file)])
    return Nav2Config(url=url, places_file=str(places_file), connect_timeout=5.0, **kw)


def _navigate(base: Any, place: str, make_plugin_host: Any, progress: list | None = None) -> Any:
    from omniact_sdk.physical import NavigateTo, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillContext

    book = StrategyBook.from_host(make_plugin_host("nav2"))
    ctx = SkillContext(devices={"base": base}, resources={STRATEGY_BOOK: book})
    if progress is not None:
        ctx.progress = lambda fraction, phase="": progress.append((fraction, phase))  # type: ignore[method-assign]
    skill = NavigateTo()
    return skill.execute(skill.Params(target_location=place), ctx)


def _sent_goals(server: Any) -> list[dict]:
    return [op for op in server.ops if op.get("op") == "send_action_goal"]


class TestNav2Base(MobileBaseContract):
    @pytest.fixture
    def make_device(self, rosbridge, places_file):
        return lambda: Nav2Base(_config(rosbridge.url, places_file), name="nav2")


# -- configuration ----------------------------------------------------------------------------


def test_places_come_from_a_toml_table(places_file, sim_base):
    cfg = Nav2Config(places_file=str(places_file))
    assert set(cfg.locations) == set(sim_base.config.locations)
    assert cfg.locations["kitchen"].x == pytest.approx(sim_base.config.locations["kitchen"].x)
    assert cfg.frame_id == "map"


@pytest.mark.parametrize("text, match", [
    ("[places]\n", "at least one place"),
    ("[places.door]\nx = 1\n", r"\{x, y\[, theta\]\}"),
    ("[places.door]\nx = 1\ny = 'a'\n", "not a number"),
    ("[places.door\n", "places file"),
])
def test_a_bad_places_table_says_what_is_wrong(tmp_path, text, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_places(path)


def test_unreachable_rosbridge_is_a_connection_error(places_file):
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    base = Nav2Base(Nav2Config(url=f"ws://127.0.0.1:{port}", places_file=str(places_file), connect_timeout=1.0))
    with pytest.raises(DeviceNotConnectedError, match="rosbridge"):
        base.configure()
    base.shutdown()


def test_plugin_registers_driver(make_plugin_host):
    assert "nav2.base" in make_plugin_host("nav2").drivers()


# -- goals -----------------------------------------------------------------------------------------


def test_navigate_to_sends_navigate_to_pose_and_maps_feedback_to_progress(rosbridge, places_file, sim_base,
                                                                           make_plugin_host):
    progress: list = []
    with Nav2Base(_config(rosbridge.url, places_file, max_speed=0.5), name="base") as base:
        out = _navigate(base, "kitchen", make_plugin_host, progress)
    assert out.code is ResultCode.OK, out.message
    assert out.data["location"] == "kitchen" and sim_base.status().location == "kitchen"
    goal = _sent_goals(rosbridge)[-1]
    assert goal["action"] == "/navigate_to_pose" and goal["action_type"] == "nav2_msgs/action/NavigateToPose"
    assert goal["args"]["pose"]["header"]["frame_id"] == "map" and goal["feedback"] is True
    fractions = [f for f, phase in progress if phase == "navigate"]
    assert fractions and max(fractions) > 0.5 and fractions[-1] >= fractions[0]
    assert progress[-1] == (1.0, "arrived")
    assert rosbridge.advertised["/speed_limit"] == "nav2_msgs/msg/SpeedLimit"
    assert rosbridge.published["/speed_limit"][-1]["speed_limit"] == 0.5


def test_initial_pose_is_published_and_localisation_read_from_amcl(rosbridge, places_file):
    rosbridge.position_std = None  # AMCL silent until it gets an initial pose
    cfg = _config(rosbridge.url, places_file, initial_place="manipulation_station")
    with Nav2Base(cfg) as base:
        deadline = time.monotonic() + 5
        while not base.status().localized and time.monotonic() < deadline:
            time.sleep(0.05)
        state = base.status()
    assert rosbridge.published["/initialpose"][-1]["header"]["frame_id"] == "map"
    assert state.localized is True and state.battery == pytest.approx(0.8)


def test_a_goal_preempted_by_another_client_is_preempted_never_ok(rosbridge, places_file):
    with Nav2Base(_config(rosbridge.url, places_file), name="ours") as ours, \
            Nav2Base(_config(rosbridge.url, places_file), name="theirs") as theirs:
        ours.go_to("kitchen", wait=False)
        time.sleep(0.3)
        theirs.go_to("entrance", wait=False)
        state = ours.wait(timeout=10)
        theirs.cancel()
    assert state.fault is NavFault.PREEMPTED and result_code(state) is ResultCode.PREEMPTED


def test_an_aborted_goal_is_failed_never_ok(rosbridge, places_file, make_plugin_host):
    rosbridge.abort_after = 0.2
    with Nav2Base(_config(rosbridge.url, places_file), name="base") as base:
        out = _navigate(base, "kitchen", make_plugin_host)
    assert out.code is ResultCode.FAILED and out.data["fault"] == "aborted" and "9000" in out.message


def test_a_rejected_goal_is_rejected_never_ok(rosbridge, places_file, make_plugin_host):
    rosbridge.reject_goals = True
    with Nav2Base(_config(rosbridge.url, places_file), name="base") as base:
        out = _navigate(base, "kitchen", make_plugin_host)
    assert out.code is ResultCode.REJECTED and out.data["fault"] == "rejected"


def test_a_cancel_by_someone_else_is_preempted(rosbridge, places_file, sim_base):
    import roslibpy

    with Nav2Base(_config(rosbridge.url, places_file), name="base") as base:
        base.go_to("kitchen", wait=False)
        time.sleep(0.3)
        other = roslibpy.Ros(rosbridge.url, transport="asyncio")
        other.run(timeout=5)
        roslibpy.Service(other, "/navigate_to_pose/_action/cancel_goal", "action_msgs/srv/CancelGoal").call(
            roslibpy.ServiceRequest({"goal_info": {"goal_id": {"uuid": [0] * 16}, "stamp": {"sec": 0, "nanosec": 0}}}),
            timeout=5)
        other.close()
        state = base.wait(timeout=10)
    assert state.status is NavStatus.CANCELLED and state.fault is NavFault.PREEMPTED


@pytest.mark.parametrize("fault, setup, code", [
    (NavFault.LOCALIZATION_LOST, lambda s: setattr(s, "position_std", 2.0), ResultCode.UNAVAILABLE),
    (NavFault.BATTERY_LOW, lambda s: setattr(s, "battery", 0.05), ResultCode.REJECTED),
], ids=["localization_lost", "battery_low"])
def test_robot_faults_refuse_the_goal_before_anything_moves(rosbridge, places_file, make_plugin_host, sim_base,
                                                            fault, setup, code):
    setup(rosbridge)
    with Nav2Base(_config(rosbridge.url, places_file), name="base") as base:
        deadline = time.monotonic() + 5  # the next /amcl_pose or /battery_state carries the fault
        while base._refusal() is None and time.monotonic() < deadline:  # noqa: SLF001 - wait for the reading
            time.sleep(0.05)
        start = sim_base.status().pose
        out = _navigate(base, "kitchen", make_plugin_host)
    assert out.code is code and out.data["fault"] == fault.value
    assert _sent_goals(rosbridge) == [] and sim_base.status().pose.distance_to(start) < 0.01


def test_unknown_place_is_refused_before_anything_moves(rosbridge, places_file, make_plugin_host):
    with Nav2Base(_config(rosbridge.url, places_file), name="base") as base:
        out = _navigate(base, "the moon", make_plugin_host)
    assert out.code is ResultCode.NOT_FOUND and _sent_goals(rosbridge) == []


def test_a_rosbridge_that_dies_mid_goal_gives_unavailable_and_the_base_is_stopped_when_it_is_back(
        make_server, places_file, sim_base, make_plugin_host):
    server = make_server()
    port = server.port
    with Nav2Base(_config(server.url, places_file), name="base") as base:
        killer = threading.Timer(0.5, server.close)
        killer.start()
        out = _navigate(base, "kitchen", make_plugin_host)
        killer.join()
        assert out.code is ResultCode.UNAVAILABLE, out.message
        assert sim_base.status().status is NavStatus.MOVING, "the robot drives on while rosbridge is down"
        revived = make_server(port=port)  # rosbridge restarts
        deadline = time.monotonic() + 10
        while sim_base.status().status is NavStatus.MOVING and time.monotonic() < deadline:
            time.sleep(0.05)
        assert sim_base.status().status is NavStatus.CANCELLED
        assert revived.cancel_all_calls == 1 and base.stops_on_reconnect == 1
        assert sim_base.status().location != "kitchen"


def test_a_link_that_stalls_without_closing_gives_unavailable_and_the_base_is_stopped_when_it_flows(
        rosbridge, places_file, sim_base, make_plugin_host):
    with Nav2Base(_config(rosbridge.url, places_file, feedback_timeout=0.5), name="base") as base:
        freezer = threading.Timer(0.3, setattr, (rosbridge, "frozen", True))
        freezer.start()
        out = _navigate(base, "kitchen", make_plugin_host)
        freezer.join()
        assert out.code is ResultCode.UNAVAILABLE and out.data.get("fault", "link_lost") == "link_lost", out.message
        assert sim_base.status().status is NavStatus.MOVING
        rosbridge.frozen = False
        deadline = time.monotonic() + 10
        while sim_base.status().status is NavStatus.MOVING and time.monotonic() < deadline:
            time.sleep(0.05)
        assert sim_base.status().status is NavStatus.CANCELLED and rosbridge.cancel_all_calls == 1
