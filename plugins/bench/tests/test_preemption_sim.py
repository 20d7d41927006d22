"""Closed loop on the MuJoCo tabletop, in real time (the monitor samples at a
wall-clock rate): the fast monitor sees rendered pixels only."""

from __future__ import annotations

import os
from typing import Any, Iterator

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytestmark = pytest.mark.sim

PICK = {"item_name": "pillbox", "source": "tray", "target": "basket"}
PICK_TRIAL = {"seed": 3, "item": "pillbox", "source": "tray", "target": "basket", "preempt": True}


@pytest.fixture
def sim() -> Iterator[dict[str, Any]]:
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_sim_mujoco.world import SimWorld

    from omniact_bench.benchmarks.sim_trials import open_loop_pick_and_place, scene_calibration, sim_rig
    from omniact_sdk.skills import SkillRegistry
    from omniact_sdk.physical import PickAndPlace

    world = SimWorld.tabletop(3, realtime_factor=1.0)
    devices = sim_rig(world)
    reg = SkillRegistry()
    reg.register(open_loop_pick_and_place())
    closed = SkillRegistry()
    closed.register(PickAndPlace())
    yield {"world": world, "devices": devices, "calibration": scene_calibration(world), "open_loop": reg,
           "closed_loop": closed}
    for d in devices.values():
        d.shutdown()
    world.close()


def _run(sim: dict[str, Any], monitor: Any, registry: str = "open_loop", reflections: Any = None) -> Any:
    from omniact_sdk.engine import Executor

    step = sim[registry].validate_step({"next_step": {"action": "pick_and_place", "parameters": PICK}})
    with Executor(sim["devices"], monitor=monitor, reflections=reflections, clock=lambda: sim["world"].time) as ex:
        return ex.execute(step).outcomes[0]


def test_object_removed_mid_carry_is_preempted(sim: dict[str, Any]) -> None:
    from omniact_sim_mujoco.perturb import Perturbation

    from omniact_sdk.memory.hierarchical import HierarchicalMemory
    from omniact_sdk.memory.store import InMemoryStore
    from omniact_sdk.monitors.fast import FastMonitor

    world = sim["world"]
    world.perturbations.schedule(Perturbation(kind="remove_object", phase="carry", delay=0.3))
    mem = HierarchicalMemory(InMemoryStore())
    out = _run(sim, FastMonitor(sim["calibration"]), reflections=mem)
    # The open-loop policy would have carried an empty gripper to the basket and reported OK.
    assert out.result.code.value == "PREEMPTED", out.result
    pre = out.result.data["preemption"]
    assert pre["anomaly"]["kind"] == "object_lost"
    onset = next(e for e in world.oracle().perturbations if e.kind == "remove_object").sim_time
    assert pre["halted_clock"] > onset  # halted after the removal, in the carry, not at its end
    assert out.result.data["last_progress"]["note"] == "carry"
    assert not sim["devices"]["arm"].get_state().moving
    assert out.verdict is not None and out.verdict["contradicts_requested_action"] is True
    assert "not visible in the basket" in out.state_update
    lesson = mem.reflections("failure")
    assert lesson and lesson[0].data["preempted"] and "pick_and_place" in lesson[0].content


def test_slip_during_carry_is_preempted(sim: dict[str, Any]) -> None:
    """The grip weakens mid-carry: the open-loop policy would carry on; the
    monitor sees the object shrink away in the wrist view and halts the arm."""
    from omniact_sim_mujoco.perturb import Perturbation

    from omniact_sdk.monitors.fast import FastMonitor

    world = sim["world"]
    world.perturbations.schedule(Perturbation(kind="slip_after_lift", phase="carry", delay=0.1))
    out = _run(sim, FastMonitor(sim["calibration"]))
    assert out.result.code.value == "PREEMPTED", out.result
    pre = out.result.data["preemption"]
    assert pre["anomaly"]["kind"] == "object_lost"
    assert pre["anomaly"]["evidence"]["put_down"] is False
    onset = next(e for e in world.oracle().perturbations if e.kind == "slip_after_lift").sim_time
    assert pre["halted_clock"] > onset
    assert out.result.data["last_progress"]["note"] == "carry"
    assert not sim["devices"]["arm"].get_state().moving


def test_crashing_monitor_still_halts_the_arm(sim: dict[str, Any]) -> None:
    from omniact_sdk.monitors.fast import FastMonitor

    from omniact_sdk.monitors.base import WatchSession

    class CrashOnEighth(WatchSession):
        def __init__(self, inner: WatchSession) -> None:
            self.inner, self.n = inner, 0

        def check(self, frames: Any) -> Any:
            self.n += 1
            if self.n == 8:
                raise MemoryError("monitor out of memory")
            return self.inner.check(frames)

    class Crashing(FastMonitor):
        def begin(self, task: Any, before: Any) -> WatchSession:
            return CrashOnEighth(super().begin(task, before))

    out = _run(sim, Crashing(sim["calibration"]), registry="closed_loop")
    assert out.result.code.value == "PREEMPTED"
    assert "MemoryError: monitor out of memory" in out.result.data["monitor_error"]
    assert not sim["devices"]["arm"].get_state().moving
    assert sim["world"].oracle().location("pillbox") != "basket"  # it never got there


def test_nominal_pick_is_not_preempted_and_verified(sim: dict[str, Any]) -> None:
    from omniact_sdk.monitors.fast import FastMonitor

    out = _run(sim, FastMonitor(sim["calibration"]), registry="closed_loop")
    assert out.result.code.value == "OK", out.result
    assert "preemption" not in out.result.data
    assert out.result.data["verification"]["achieved"] is True
    assert out.state_update == "The pillbox moved from the tray into the basket."
    assert set(out.verdict) >= {"observed_changes", "objects_moved_or_removed", "state_update", "confidence"}


@pytest.mark.parametrize("perturbation", [None, {"kind": "slip_after_lift", "phase": "carry", "delay": 0.1}])
def test_white_bowl_is_watched_by_depth(perturbation: Any) -> None:
    """The hue watch only sees a white bowl stall; with the cameras' depth streams
    the depth watch halts its slip and leaves its nominal pick alone."""
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_bench.benchmarks.monitor_cases import Trial
    from omniact_bench.benchmarks.sim_trials import run_live_trial
    from omniact_sdk.monitors.fast import FastMonitor

    trial = Trial(id="bowl", seed=40003, item="bowl", source="table", target="basket", perturbation=perturbation)
    res = run_live_trial(trial, ["front", "side", "wrist"], 320, 240, 10.0, lambda cal: FastMonitor(cal),
                         depth=("front", "side", "wrist"))
    if perturbation is None:
        assert res["code"] == "OK" and not res["preempted"], res
    else:
        assert res["preempted"] and res["anomaly"] == "object_lost", res
        assert res["halted_sim"] > res["onset_sim"]


def test_live_trials_say_whether_a_halt_caught_a_natural_failure() -> None:
    """The live benchmark's oracle labelling: a run whose object leaves the fingers by itself (no perturbation;
    seed 40793 of the tuning range drops the pillbox while lifting it) and is halted is a natural failure
    caught, not a false halt; a clean run held its object and lost nothing."""
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_bench.benchmarks.monitor_cases import Trial
    from omniact_bench.benchmarks.sim_trials import run_live_trial
    from omniact_sdk.monitors.fast import FastMonitor

    cams = ("front", "side", "wrist")
    dropped = run_live_trial(Trial(id="drop", seed=40793, item="pillbox", source="tray", target="table",
                                   lighting=0.88, camera_noise=8.0, preempt=True),
                             cams, 320, 240, 10.0, lambda cal: FastMonitor(cal), depth=cams)
    assert dropped["held_once"] and dropped["released_sim"] is not None and dropped["final_location"] != "table"
    if dropped["preempted"]:  # (the monitor's call; the labelling is what is tested)
        assert dropped["lost_by_itself"] and dropped["released_sim"] <= dropped["halted_sim"]
    clean = run_live_trial(Trial(id="clean", **PICK_TRIAL), cams, 320, 240, 10.0, lambda cal: FastMonitor(cal),
                           depth=cams)
    assert clean["code"] == "OK" and clean["held_once"] and not clean["lost_by_itself"]
    assert clean["final_location"] == "basket"
