"""The core's physical skills on the mock HAL: the camera-and-calibration
grasp, the generic navigation and the detector observation; strategy choice;
and which deployments offer which skill, without connecting to anything."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from omniact_sdk.actions import ResultCode
from omniact_sdk.hal import ArmLimits, Box, Pose2D
from omniact_sdk.physical import GetObservation, NavigateTo, PickAndPlace, StrategyBook
from omniact_sdk.physical.calibrated_grasp import CalibratedGraspSettings
from omniact_sdk.physical.detection import Detection
from omniact_sdk.physical.strategies import STRATEGY_BOOK, GraspStrategy, NavigationStrategy
from omniact_sdk.skills import SkillContext
from omniact_sdk.testing.mock_hal import (
    MockArm, MockArmConfig, MockBase, MockBaseConfig, MockCamera, MockCameraConfig, MockGripper,
    MockGripperConfig,
)

ROOT = Path(__file__).resolve().parents[2]
FAST = dict(speed_scale=200.0)
# A camera 1 m above (0.5, 0) looking straight down; image x along base x, image y against base y.
CALIBRATION = {
    "camera": "cam",
    "intrinsics": {"fx": 100.0, "fy": 100.0, "cx": 16.0, "cy": 12.0},
    "camera_to_base": [[1, 0, 0, 0.5], [0, -1, 0, 0.0], [0, 0, -1, 1.0], [0, 0, 0, 1]],
    "surface_z": 0.0,
    "grasp_z": 0.02,
    "places": {"tray": {"x": 0.3, "y": -0.3, "z": 0.05}, "basket": {"x": 0.3, "y": 0.3, "z": 0.08, "radius": 0.1},
               "table": {"x": 0.55, "y": 0.0, "z": 0.03, "radius": 0.2}},
}
DETECTOR = {"detector": "color", "detector_options": {"colors": {"cup": [200, 20, 20], "book": [20, 20, 200]}}}


@pytest.fixture
def core_book(make_plugin_host):
    return StrategyBook.from_host(make_plugin_host())  # the core's plugins only


@pytest.fixture
def desk(core_book):
    arm = MockArm(MockArmConfig(limits=ArmLimits(workspace=Box(min=(-0.2, -0.8, 0.0), max=(0.9, 0.8, 1.0))), **FAST),
                  name="arm")
    gripper = MockGripper(MockGripperConfig(object_width=0.03, **FAST), name="gripper")
    cam = MockCamera(MockCameraConfig(width=32, height=24), name="cam")
    cam.blobs["cup"] = (20, 8, 24, 12, (200, 20, 20))  # centroid (21.5, 9.5) -> base (0.555, 0.025)
    for d in (arm, gripper, cam):
        d.configure().activate()
    ctx = SkillContext(devices={"arm": arm, "gripper": gripper, "cam": cam},
                       settings={"skills": dict(DETECTOR), "calibrated_grasp": CALIBRATION},
                       resources={STRATEGY_BOOK: core_book})
    yield ctx
    for d in (arm, gripper, cam):
        d.shutdown()


def pick(ctx, **params):
    skill = PickAndPlace()
    return skill.execute(skill.Params(**params), ctx)


# -- pick_and_place: camera and calibration ---------------------------------------


def test_pixel_to_base_through_the_calibration():
    cal = CalibratedGraspSettings.model_validate(CALIBRATION)
    assert cal.to_base(Detection("cup", pixel=(21.5, 9.5))) == pytest.approx((0.555, 0.025, 0.0))
    # A detector with depth: 0.9 m in front of the camera, 0.1 m to its right.
    assert cal.to_base(Detection("cup", pixel=(0, 0), position=(0.1, 0.0, 0.9))) == pytest.approx((0.6, 0.0, 0.1))
    with pytest.raises(ValueError, match="orthonormal"):
        CalibratedGraspSettings.model_validate(dict(CALIBRATION, camera_to_base=[[2, 0, 0, 0], [0, 1, 0, 0],
                                                                                 [0, 0, 1, 0], [0, 0, 0, 1]]))


def test_calibrated_pick_goes_to_the_detected_point_and_the_named_place(desk):
    out = pick(desk, item_name="cup", source="table", target="tray")
    assert out.code is ResultCode.OK, out.message
    assert out.data["picked_at"] == pytest.approx([0.555, 0.025])
    poses = [target for kind, target, _ in desk.devices["arm"].commands if kind == "linear"]
    grasp = [p for p in poses if p.z == pytest.approx(0.02)]
    assert grasp and (grasp[0].x, grasp[0].y) == pytest.approx((0.555, 0.025))
    assert any((p.x, p.y, p.z) == pytest.approx((0.3, -0.3, 0.05)) for p in poses)  # released at the tray
    assert all(p.z >= 0.02 - 1e-9 for p in poses)
    assert desk.devices["arm"].get_state().tcp_pose.z > 0.05  # retreated


def test_calibrated_pick_reports_an_empty_grasp(desk):
    desk.devices["gripper"].object_width = None
    out = pick(desk, item_name="cup", target="tray")
    assert out.code is ResultCode.FAILED and "closed on nothing" in out.message


@pytest.mark.parametrize("params, code, words", [
    (dict(item_name="book", target="tray"), ResultCode.NOT_FOUND, "no book seen"),
    (dict(item_name="cup", target="sofa"), ResultCode.NOT_FOUND, "unknown target"),
    (dict(item_name="cup", source="basket", target="tray"), ResultCode.NOT_FOUND, "not found on the basket"),
])
def test_calibrated_pick_refusals(desk, params, code, words):
    out = pick(desk, **params)
    assert out.code is code and words in out.message
    assert not desk.devices["arm"].commands  # nothing moved


def test_calibrated_pick_outside_the_workspace_is_rejected(desk):
    far = dict(CALIBRATION, places=dict(CALIBRATION["places"], tray={"x": 1.5, "y": 0.0, "z": 0.05}))
    desk.settings["calibrated_grasp"] = far
    out = pick(desk, item_name="cup", target="tray")
    assert out.code is ResultCode.REJECTED and "workspace" in out.message


def test_calibrated_pick_stops_when_cancelled(desk):
    desk.cancel.cancel("monitor")
    out = pick(desk, item_name="cup", target="tray")
    assert out.code is ResultCode.CANCELLED


def test_calibrated_pick_without_calibration_says_what_to_configure(desk):
    del desk.settings["calibrated_grasp"]
    out = pick(desk, item_name="cup", target="tray")
    assert out.code is ResultCode.UNAVAILABLE and "[settings.calibrated_grasp]" in out.message


def test_no_arm_is_unavailable(core_book):
    out = pick(SkillContext(resources={STRATEGY_BOOK: core_book}), item_name="cup", target="tray")
    assert out.code is ResultCode.UNAVAILABLE and "no arm" in out.message


# -- navigate_to: the generic base strategy ---------------------------------------

PLACES = {"dock": Pose2D(x=0, y=0), "entrance": Pose2D(x=3, y=1), "kitchen": Pose2D(x=-2, y=2),
          "garage": Pose2D(x=9, y=9)}


@pytest.fixture
def home(core_book):
    base = MockBase(MockBaseConfig(locations=PLACES, allowed_locations=["dock", "entrance", "kitchen"],
                                   speed_scale=20.0), name="base")
    base.configure().activate()
    progress = []
    ctx = SkillContext(devices={"base": base}, resources={STRATEGY_BOOK: core_book},
                       on_progress=lambda f, note: progress.append((f, note)))
    ctx.seen = progress  # type: ignore[attr-defined]
    yield ctx
    base.shutdown()


def nav(ctx, **params):
    skill = NavigateTo()
    return skill.execute(skill.Params(**params), ctx)


def test_navigation_arrives_and_reports_progress(home):
    out = nav(home, target_location="Entrance")
    assert out.code is ResultCode.OK and out.data["location"] == "entrance"
    assert home.devices["base"].status().pose.distance_to(PLACES["entrance"]) < 1e-6
    fractions = [f for f, _ in home.seen]
    assert fractions[0] == 0.0 and fractions[-1] == 1.0 and fractions == sorted(fractions)


@pytest.mark.parametrize("params, code", [
    (dict(target_location="the moon"), ResultCode.NOT_FOUND),
    (dict(target_location="garage"), ResultCode.REJECTED),
    (dict(target_location="kitchen", with_item="tea"), ResultCode.REJECTED),
])
def test_navigation_refusals(home, params, code):
    assert nav(home, **params).code is code
    assert home.devices["base"].status().status.value == "idle"


def test_navigation_blocked_is_a_failure(home):
    home.devices["base"].faults.stall_at(0.4)
    out = nav(home, target_location="entrance")
    assert out.code is ResultCode.FAILED and "blocked" in out.message


def test_navigation_cancel_stops_the_base(home):
    home.devices["base"].faults.clear()
    slow = MockBase(MockBaseConfig(locations=PLACES, speed_scale=1.0), name="base")
    slow.configure().activate()
    home.devices = {"base": slow}
    threading.Timer(0.2, home.cancel.cancel).start()
    out = nav(home, target_location="entrance")
    assert out.code is ResultCode.CANCELLED
    time.sleep(0.1)
    pose = slow.status().pose
    assert 0 < pose.distance_to(PLACES["dock"]) < PLACES["entrance"].distance_to(PLACES["dock"])
    assert slow.status().status.value == "cancelled"
    slow.shutdown()


# -- get_observation: camera + detector ---------------------------------------------


def observe(ctx, target=""):
    skill = GetObservation()
    return skill.execute(skill.Params(target=target), ctx)


def test_observation_lists_what_the_detector_sees(desk):
    out = observe(desk)
    assert out.code is ResultCode.OK and out.data["visible_objects"] == ["cup"]
    assert out.data["frames"][0]["detections"][0]["pixel"] == [21.5, 9.5]
    assert observe(desk, "cup").data["target_visible"] is True
    book = observe(desk, "books")
    assert book.data["target_visible"] is False and "not visible" in book.message
    assert "looking at the plant" in observe(desk, "plant").message


def test_observation_needs_a_detector(desk):
    desk.settings["skills"] = {}
    out = observe(desk)
    assert out.code is ResultCode.UNAVAILABLE and "detector" in out.message


# -- strategy choice ----------------------------------------------------------------


def test_named_strategy_and_unknown_names(desk, core_book):
    desk.settings["skills"] = dict(DETECTOR, pick_and_place="learned_policy")
    out = pick(desk, item_name="cup", target="tray")
    assert out.code is ResultCode.UNAVAILABLE and "calibrated_grasp" in out.message  # names what exists
    assert core_book.choose(GraspStrategy, "calibrated_grasp", desk.devices["arm"],
                            desk.devices["gripper"]).name == "calibrated_grasp"


def test_every_bundled_driver_gets_a_strategy_by_configuration_alone(make_plugin_host):
    """Built, never connected: the real drivers' classes with loopback configs."""
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_keenon.base import KeenonBase, KeenonConfig
    from omniact_sim_mujoco.drivers import SimArm, SimBase, SimGripper
    from omniact_ur5e.arm import UR5eArm, UR5eConfig
    from omniact_ur5e.robotiq import Robotiq2F85, Robotiq2F85Config

    book = StrategyBook.from_host(make_plugin_host("*"))
    ur = (UR5eArm(UR5eConfig(host="127.0.0.1")), Robotiq2F85(Robotiq2F85Config(host="127.0.0.1")))
    assert book.choose(GraspStrategy, "", *ur).name == "calibrated_grasp"
    assert book.choose(GraspStrategy, "", SimArm(), SimGripper()).name == "sim_mujoco.scripted_expert"
    keenon = KeenonBase(KeenonConfig(bridge_url="http://127.0.0.1:9", locations=PLACES))
    assert book.choose(NavigationStrategy, "", keenon).name == "drive_to_place"
    assert book.choose(NavigationStrategy, "", SimBase()).name == "sim_mujoco.navigation"


# -- which deployments offer which skill (the CLI, connecting to nothing) -----------------


@pytest.mark.parametrize("deployment, offered, not_offered", [
    ("sim_desk.toml", {"pick_and_place", "get_observation"}, {"navigate_to"}),
    ("sim_desk_rtu.toml", {"pick_and_place", "get_observation"}, {"navigate_to"}),
    ("ur5e_desk.toml", {"pick_and_place"}, {"navigate_to", "get_observation"}),
    ("sim_home.toml", {"navigate_to", "get_observation"}, {"pick_and_place"}),
    ("keenon_home.toml", {"navigate_to"}, {"pick_and_place", "get_observation"}),
    ("nav2_home.toml", {"navigate_to", "get_observation"}, {"pick_and_place"}),
])
def test_deployments_offer_the_skills_their_devices_serve(run_cli, deployment, offered, not_offered):
    proc = run_cli("skills", "--json", "--config", str(ROOT / "examples" / "deployments" / deployment))
    assert proc.returncode == 0, proc.stderr
    names = {s["name"] for s in json.loads(proc.stdout)}
    assert offered <= names and not (not_offered & names)
    assert "speak" in names  # skills that need no hardware stay


def test_a_deployment_without_devices_lists_the_whole_action_space(run_cli):
    proc = run_cli("skills", "--json")
    names = {s["name"] for s in json.loads(proc.stdout)}
    assert {"pick_and_place", "navigate_to", "get_observation"} <= names


def test_an_unknown_driver_is_named(run_cli, tmp_path):
    f = tmp_path / "d.toml"
    f.write_text('[devices.arm]\ndriver = "acme.arm"\n')
    proc = run_cli("skills", "--config", str(f))
    assert proc.returncode != 0 and "devices.arm.driver: unknown driver 'acme.arm'" in proc.stderr




# -- a plugin's strategy (the slot a learned policy fills) ---------------------------


class _Policy(GraspStrategy):
    name = "test.policy"

    def accepts(self, arm, gripper):
        return isinstance(arm, MockArm)

    def pick_and_place(self, arm, gripper, params, ctx):
        from omniact_sdk.actions import SkillResult

        return SkillResult.success(f"policy moved the {params.item_name}")


class _PolicyPlugin:
    from omniact_sdk import hookimpl

    @hookimpl
    def omniact_register_skill_strategies(self, register):
        register(_Policy())


class _BrokenPlugin:
    from omniact_sdk import hookimpl

    @hookimpl
    def omniact_register_skill_strategies(self, register):
        register("not a strategy")


def test_a_plugin_strategy_wins_over_the_core_and_config_can_name_the_core(desk, make_plugin_host):
    desk.resources[STRATEGY_BOOK] = StrategyBook.from_host(make_plugin_host(plugins={"test.policy": _PolicyPlugin()}))
    assert pick(desk, item_name="cup", target="tray").message == "policy moved the cup"
    desk.settings["skills"] = dict(DETECTOR, pick_and_place="calibrated_grasp")
    out = pick(desk, item_name="cup", target="tray")
    assert out.code is ResultCode.OK and out.data["picked_at"] == pytest.approx([0.555, 0.025])


def test_a_plugin_registering_garbage_is_reported_and_skipped(make_plugin_host):
    host = make_plugin_host(plugins={"test.broken": _BrokenPlugin()}, strict=False)
    names = {s.name for s in host.skill_strategies()}
    assert "calibrated_grasp" in names
    rec = next(r for r in host.records() if r.name == "test.broken")
    assert rec.status == "failed" and "SkillStrategy" in rec.error
