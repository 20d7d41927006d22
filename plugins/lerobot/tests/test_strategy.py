"""The ``lerobot`` pick_and_place strategy in the MuJoCo tabletop: the skill's
own path (settings, strategy book, HAL devices), cancellation per tick, a
policy reset per call, refusals that say why."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from omniact_sdk.physical import PickAndPlace, PickAndPlaceParams
from omniact_sdk.physical.strategies import STRATEGY_BOOK, StrategyBook
from omniact_sdk.skills import SkillContext

pytestmark = pytest.mark.sim


def _ctx(devices: dict[str, Any], checkpoint: Path, **lerobot: Any) -> SkillContext:
    from omniact_sim_mujoco.strategies import ScriptedExpertGrasp

    from omniact_lerobot.strategy import LeRobotGrasp

    settings = {"skills": {"pick_and_place": "lerobot"},
                "lerobot": {"checkpoint": str(checkpoint), "max_seconds": 1.5, **lerobot}}
    ctx = SkillContext(devices=devices, settings=settings)
    ctx.resources[STRATEGY_BOOK] = StrategyBook([ScriptedExpertGrasp(), LeRobotGrasp()])
    return ctx


CUP = PickAndPlaceParams(item_name="cup", source="table", target="basket")


def test_policy_drives_the_arm_each_tick(sim_devices: dict[str, Any], tiny_checkpoint: Path) -> None:
    from omniact_lerobot.checkpoint import load_policy

    arm = sim_devices["arm"]
    world = arm.world
    start_q, t0 = arm.get_state().joints, world.time
    loaded = load_policy(str(tiny_checkpoint))
    resets = []
    real_reset = loaded.policy.reset
    loaded.policy.reset = lambda: (resets.append(1), real_reset())[1]  # count, then reset for real
    try:
        ctx = _ctx(sim_devices, tiny_checkpoint)
        first = PickAndPlace().execute(CUP, ctx)
        second = PickAndPlace().execute(CUP, ctx)
    finally:
        loaded.policy.reset = real_reset
    for result in (first, second):
        # four training steps cannot pick anything up: the strategy says so instead of claiming success
        assert result.code.value in ("FAILED", "TIMEOUT"), result
        assert result.data["strategy"] == "lerobot" and result.data["ticks"] == 15
        assert result.data["infer_ms_per_tick"] > 0
    assert len(resets) == 2  # a fresh action queue per call
    # the sim stepped one control period per tick (plus the brake after each halt)
    assert 2 * 1.5 - 1e-6 <= world.time - t0 < 2 * 1.5 + 0.5
    assert max(abs(a - b) for a, b in zip(arm.get_state().joints, start_q)) > 1e-3


def test_cancel_stops_within_one_tick(sim_devices: dict[str, Any], tiny_checkpoint: Path) -> None:
    arm = sim_devices["arm"]
    world = arm.world
    ctx = _ctx(sim_devices, tiny_checkpoint, max_seconds=10.0)
    marks: dict[str, float] = {}
    moves: list[float] = []
    real_move = arm.move_joints

    def move(*a: Any, **k: Any) -> Any:
        moves.append(world.time)
        return real_move(*a, **k)

    def progress(fraction: float, note: str) -> None:
        if len(moves) == 5 and "cancel" not in marks:
            marks["cancel"] = world.time
            ctx.cancel.cancel("monitor: halt")

    arm.move_joints = move  # type: ignore[method-assign]
    ctx.on_progress = progress
    try:
        result = PickAndPlace().execute(CUP, ctx)
    finally:
        del arm.move_joints
    assert result.code.value == "CANCELLED"
    assert "monitor: halt" in result.message
    assert len(moves) == 5, "no arm command after the cancel"
    assert world.time - marks["cancel"] <= 0.1 + 1e-6  # the tick in progress, no more


def test_a_task_it_was_not_trained_on_is_refused(sim_devices: dict[str, Any], tiny_checkpoint: Path) -> None:
    result = PickAndPlace().execute(PickAndPlaceParams(item_name="bottle", source="tray", target="table"),
                                    _ctx(sim_devices, tiny_checkpoint))
    assert result.code.value == "REJECTED"
    assert "put the cup in the basket" in result.message


def test_cameras_must_match_the_training_size(sim_devices: dict[str, Any], tiny_checkpoint: Path,
                                              make_world: Any) -> None:
    from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig

    world = sim_devices["arm"].world
    big = SimCamera(SimCameraConfig(camera="front", width=80, height=64), world=world, name="front")
    big.configure()
    big.activate()
    try:
        result = PickAndPlace().execute(CUP, _ctx({**sim_devices, "front": big}, tiny_checkpoint))
    finally:
        big.shutdown()
    assert result.code.value == "UNAVAILABLE" and "32x40" in result.message


def test_not_named_means_not_used(sim_devices: dict[str, Any], tiny_checkpoint: Path) -> None:
    """An explicit strategy never becomes the default, even registered last."""
    ctx = _ctx(sim_devices, tiny_checkpoint)
    ctx.settings = {"lerobot": {"checkpoint": str(tiny_checkpoint)}}
    result = PickAndPlace().execute(CUP, ctx)
    assert "strategy" not in result.data  # the scripted expert ran
    assert result.ok, result


def test_no_checkpoint_configured(sim_devices: dict[str, Any], tiny_checkpoint: Path) -> None:
    ctx = _ctx(sim_devices, tiny_checkpoint)
    ctx.settings["lerobot"]["checkpoint"] = ""
    result = PickAndPlace().execute(CUP, ctx)
    assert result.code.value == "UNAVAILABLE" and "checkpoint" in result.message


def test_plugin_registers_the_strategy_and_command() -> None:
    from omniact_sdk.plugins import PluginHost

    host = PluginHost()
    assert "lerobot" in [s.name for s in host.skill_strategies()]


def test_a_monitor_halt_through_the_executor_stops_the_policy(sim_devices: dict[str, Any],
                                                              tiny_checkpoint: Path) -> None:
    """The real executor, its frame pump and watcher: the monitor's anomaly cancels the call and
    latches the devices; the rollout ends within the tick it was in."""
    from omniact_sdk.engine import Executor
    from omniact_sdk.monitors import Anomaly, Monitor, Verification, WatchSession
    from omniact_sdk.monitors.verdict import Verdict
    from omniact_sdk.skills import SkillRegistry

    arm = sim_devices["arm"]
    world = arm.world
    seen: dict[str, float] = {}
    moves: list[float] = []
    real_move = arm.move_joints

    def move(*a: Any, **k: Any) -> Any:
        moves.append(world.time)
        return real_move(*a, **k)

    class HaltAfterMoves(WatchSession):
        def check(self, frames: Any) -> Any:
            if len(moves) >= 3 and "halt" not in seen:
                seen["halt"] = world.time
                seen["moves"] = len(moves)
                return Anomaly(kind="object_lost", message="test: halt now")
            return None

    class Halting(Monitor):
        name = "halting"

        def begin(self, task: Any, before: Any) -> WatchSession:
            return HaltAfterMoves()

        def verify(self, task: Any, before: Any, during: Any, after: Any) -> Verification:
            return Verification(self.name, Verdict(state_update="n/a", confidence="low"), None)

    from omniact_sim_mujoco.strategies import ScriptedExpertGrasp

    from omniact_lerobot.strategy import LeRobotGrasp

    reg = SkillRegistry()
    reg.register(PickAndPlace())
    step = reg.validate_step({"next_step": {"action": "pick_and_place",
                                            "parameters": {"item_name": "cup", "source": "table", "target": "basket"}}})
    settings = {"skills": {"pick_and_place": "lerobot"},
                "lerobot": {"checkpoint": str(tiny_checkpoint), "max_seconds": 60.0}}
    ex = Executor(sim_devices, settings=settings, monitor=Halting(),
                  resources={STRATEGY_BOOK: StrategyBook([ScriptedExpertGrasp(), LeRobotGrasp()])})
    arm.move_joints = move  # type: ignore[method-assign]
    try:
        # real time, so the wall-clock frame pump sees the rollout while it runs
        world.realtime_factor = 1.0
        out = ex.execute(step).outcomes[0]
    finally:
        del arm.move_joints
        ex.close()
    assert out.result.code.value == "PREEMPTED", out.result
    assert "halt" in seen
    # at most the command of the tick in progress when the halt came (the latch refuses any later one)
    assert len(moves) <= seen["moves"] + 1
    assert moves[-1] - seen["halt"] <= 0.1 + 1e-6


def test_a_wavering_close_command_keeps_squeezing(sim_devices: dict[str, Any], tiny_checkpoint: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A regressed gripper command flickers around the close threshold while it holds: once
    closing, only a command over ``open_above`` opens the fingers again."""
    from omniact_lerobot import strategy

    widths = iter([0.08, 0.0, 0.02, 0.005, 0.025, 0.0, 0.06] + [0.08] * 100)
    arm, gripper = sim_devices["arm"], sim_devices["gripper"]
    hold = {f"{j}.pos": q for j, q in zip(arm.joint_names, arm.get_state().joints)}
    monkeypatch.setattr(strategy._Rollout, "_act", lambda self, obs: {**hold, "gripper.width": next(widths)})
    calls: list[str] = []
    inside: list[int] = []  # the driver's close() may move the fingers itself: count the strategy's calls only
    real_close, real_move = gripper.close, gripper.move_to

    def close(*a: Any, **k: Any) -> Any:
        calls.append("close")
        inside.append(1)
        try:
            return real_close(*a, **k)
        finally:
            inside.pop()

    def move_to(w: float, *a: Any, **k: Any) -> Any:
        if not inside:
            calls.append(f"open {w:.2f}")
        return real_move(w, *a, **k)

    monkeypatch.setattr(gripper, "close", close)
    monkeypatch.setattr(gripper, "move_to", move_to)
    result = PickAndPlace().execute(CUP, _ctx(sim_devices, tiny_checkpoint, max_seconds=1.0))
    assert calls == ["open 0.08", "close", "open 0.06", "open 0.08"], calls
    assert result.code.value == "FAILED"  # nothing between the fingers: never held
