"""The physical skills through the SDK's own paths: registry, validation,
SkillContext with devices, cancellation and progress."""

from __future__ import annotations

import threading
import time
from typing import Any, Callable

import pytest

from omniact_sdk.skills import SkillContext

pytestmark = pytest.mark.sim


@pytest.fixture
def registry() -> Any:
    from omniact_sdk.skills import SkillRegistry

    from omniact_sdk.physical import GetObservation, NavigateTo, PickAndPlace

    reg = SkillRegistry()
    for s in (PickAndPlace(), NavigateTo(), GetObservation()):
        reg.register(s, owner="sim_mujoco")
    return reg


def call(registry: Any, ctx: SkillContext, action: str, **parameters: Any) -> Any:
    step = registry.validate_step({"next_step": {"action": action, "parameters": parameters}})
    bound = step.calls[0]
    return bound.skill.execute(bound.params, ctx)


@pytest.fixture
def table_ctx(tabletop: Any, activate: Callable[[Any], Any]) -> Any:
    from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper


    devices = {"arm": activate(SimArm(world=tabletop, name="arm")),
               "gripper": activate(SimGripper(world=tabletop, name="gripper")),
               "front_cam": activate(SimCamera(SimCameraConfig(camera="front"), world=tabletop, name="front_cam")),
               "wrist_cam": activate(SimCamera(SimCameraConfig(camera="wrist"), world=tabletop, name="wrist_cam"))}
    yield SkillContext(devices=devices)
    for d in devices.values():
        d.shutdown()


@pytest.fixture
def home_ctx(home: Any, activate: Callable[[Any], Any]) -> Any:
    from omniact_sim_mujoco.drivers import SimBase, SimCamera, SimCameraConfig


    devices = {"base": activate(SimBase(world=home, name="base")),
               "head_cam": activate(SimCamera(SimCameraConfig(camera="base_camera", scene="home"), world=home,
                                            name="head_cam"))}
    yield SkillContext(devices=devices)
    for d in devices.values():
        d.shutdown()


def test_sentences_use_parameter_names(registry: Any) -> None:
    import re

    for skill in registry:
        fields = set(skill.Params.model_fields)
        for sentence in skill.sentences:
            slots = set(re.findall(r"\{(\w+)\}", sentence.split("|")[0]))
            assert slots <= fields, (skill.name, sentence)
    assert registry.get("get_observation").action_type.value == "sense"
    assert registry.get("pick_and_place").domain.value == "physical"


def test_pick_and_place_reports_progress(registry: Any, table_ctx: SkillContext, tabletop: Any) -> None:
    notes: list[tuple[float, str]] = []
    table_ctx.on_progress = lambda f, n: notes.append((f, n))
    result = call(registry, table_ctx, "pick_and_place", item_name="pillbox", source="tray", target="basket")
    assert result.ok, result.message
    fractions = [f for f, _ in notes]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert [n for _, n in notes][:4] == ["start", "approach", "descend", "grasp"]
    tabletop.settle(0.3)
    assert tabletop.oracle().location("pillbox") == "basket"


def test_pick_and_place_without_source_finds_the_object(registry: Any, table_ctx: SkillContext, tabletop: Any) -> None:
    result = call(registry, table_ctx, "pick_and_place", item_name="cup", target="tray")
    assert result.ok and result.data["source"] == "table"


def test_cancel_stops_the_arm_promptly(registry: Any, table_ctx: SkillContext, tabletop: Any) -> None:
    marks: dict[str, float] = {}

    def progress(fraction: float, note: str) -> None:
        if note == "carry":
            marks["cancel_at"] = tabletop.time
            table_ctx.cancel.cancel("monitor verdict")

    table_ctx.on_progress = progress
    result = call(registry, table_ctx, "pick_and_place", item_name="pillbox", source="tray", target="basket")
    assert result.code.value == "CANCELLED"
    assert tabletop.time - marks["cancel_at"] < 1.6  # cancelled on the next tick, then braked and settled
    assert not table_ctx.devices["arm"].get_state().moving
    assert tabletop.oracle().location("pillbox") != "basket"


def test_cancel_from_another_thread_in_real_time(make_world: Callable[..., Any], registry: Any,
                                                activate: Callable[[Any], Any]) -> None:
    from omniact_sim_mujoco.drivers import SimArm, SimGripper


    world = make_world("tabletop", 0, realtime_factor=1.0)
    ctx = SkillContext(devices={"arm": activate(SimArm(world=world)), "gripper": activate(SimGripper(world=world))})
    out: dict[str, Any] = {}

    def run() -> None:
        out["result"] = call(registry, ctx, "pick_and_place", item_name="sponge", source="tray", target="basket")
        out["done"] = time.monotonic()

    t = threading.Thread(target=run)
    t.start()
    time.sleep(1.0)
    cancelled = time.monotonic()
    ctx.cancel.cancel()
    t.join(5.0)
    assert out["result"].code.value == "CANCELLED"
    assert out["done"] - cancelled < 2.0  # includes braking to a stop in real time
    assert ctx.cancel.reason == "cancelled"


def test_tabletop_observation(registry: Any, table_ctx: SkillContext) -> None:
    result = call(registry, table_ctx, "get_observation")
    assert result.ok
    assert {"pillbox", "bottle", "book"} <= set(result.data["visible_objects"])
    assert [f["camera"] for f in result.data["frames"]] == ["front_cam", "wrist_cam"]
    frames = table_ctx.resources["sim_mujoco.last_frames"]
    assert frames[0].image.shape == (240, 320, 3)
    check = call(registry, table_ctx, "get_observation", target="pillbox")
    assert check.data["target_visible"] is True


def test_navigate_and_check_the_umbrella(registry: Any, home_ctx: SkillContext, home: Any) -> None:
    result = call(registry, home_ctx, "navigate_to", target_location="entrance")
    assert result.ok and result.data["location"] == "entrance", result.message
    seen = call(registry, home_ctx, "get_observation", target="umbrella")
    assert seen.ok and seen.data["target_visible"] is True and seen.data["location"] == "entrance"
    assert home.oracle().base.place == "entrance"


def test_missing_umbrella_is_not_visible(registry: Any, home_ctx: SkillContext, home: Any) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    home.perturbations.schedule(Perturbation(kind="missing_at_start", target="umbrella"))
    assert call(registry, home_ctx, "navigate_to", target_location="entrance").ok
    seen = call(registry, home_ctx, "get_observation", target="umbrella")
    assert seen.ok and seen.data["target_visible"] is False and "not visible" in seen.message


def test_remote_on_the_sofa(registry: Any, home_ctx: SkillContext) -> None:
    assert call(registry, home_ctx, "navigate_to", target_location="sofa").ok
    seen = call(registry, home_ctx, "get_observation", target="remote control")
    assert seen.data["target_visible"] is True


def test_navigation_refusals(registry: Any, home_ctx: SkillContext) -> None:
    r = call(registry, home_ctx, "navigate_to", target_location="the moon")
    assert r.code.value == "NOT_FOUND" and "entrance" in r.message
    r = call(registry, home_ctx, "navigate_to", target_location="kitchen", with_item="umbrella")
    assert r.code.value == "REJECTED"


def test_navigation_cancel(registry: Any, home_ctx: SkillContext, home: Any) -> None:
    def progress(fraction: float, note: str) -> None:
        if fraction > 0.3:
            home_ctx.cancel.cancel()

    home_ctx.on_progress = progress
    r = call(registry, home_ctx, "navigate_to", target_location="kitchen")
    assert r.code.value == "CANCELLED"
    st = home_ctx.devices["base"].status()
    assert st.status.value == "cancelled" and st.location != "kitchen"
    assert home.oracle().base.place != "kitchen"


def test_skills_without_devices_are_unavailable(registry: Any) -> None:
    ctx = SkillContext()
    assert call(registry, ctx, "pick_and_place", item_name="cup", source="table", target="tray").code.value == "UNAVAILABLE"
    r = call(registry, ctx, "navigate_to", target_location="sofa")
    assert r.code.value == "UNAVAILABLE" and "sim_mujoco.base" in r.message
    assert call(registry, ctx, "get_observation").code.value == "UNAVAILABLE"
