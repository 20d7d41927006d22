"""The object-agnostic tiers on rendered MuJoCo episodes: the depth tier
(3-D change in the target from calibrated depth cameras), the learned CNN,
and the cascade that asks them by cost. White and black objects included."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from omniact_sdk.monitors.base import Monitor, MonitorError, NullSession, Verification, WatchTask  # noqa: E402
from omniact_sdk.monitors.verdict import Verdict  # noqa: E402

ROOT = Path(__file__).parents[2]
# Seeds from the training range (never an evaluation seed).
CASES = {
    "bowl_ok": dict(id="a", seed=40011, item="bowl", source="table", target="basket"),
    "bowl_removed": dict(id="b", seed=40012, item="bowl", source="table", target="tray",
                         perturbation={"kind": "remove_object", "phase": "carry", "delay": 0.2}),
    "remote_ok": dict(id="c", seed=40013, item="remote", source="table", target="tray"),
}


def _episode(name: str) -> tuple[Any, dict[str, Any]]:
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_bench.benchmarks.monitor_cases import REMOTE_LAYOUT, Trial
    from omniact_bench.benchmarks.sim_trials import run_offline_trial

    kw: dict[str, Any] = dict(CASES[name])
    if kw["item"] == "remote":
        kw["objects"] = REMOTE_LAYOUT
    trial = Trial(**kw)
    task = WatchTask("pick_and_place", {"item_name": trial.item, "source": trial.source, "target": trial.target})
    return task, run_offline_trial(trial, ["front", "side", "wrist"], 320, 240, depth=("front", "side"))


@pytest.fixture(scope="module")
def episodes() -> dict[str, tuple[Any, dict[str, Any]]]:
    return {name: _episode(name) for name in CASES}


@pytest.mark.sim
def test_sim_camera_gives_depth_through_the_hal() -> None:
    pytest.importorskip("omniact_sim_mujoco")
    import numpy as np

    from omniact_sim_mujoco.calibration import camera_geometry
    from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.monitors.depth import _points

    world = SimWorld.tabletop(40001)
    cams = [SimCamera(SimCameraConfig(camera="front", depth=True), world=world, name="front"),
            SimCamera(SimCameraConfig(camera="front", stream="depth"), world=world, name="front_depth"),
            SimCamera(SimCameraConfig(camera="side"), world=world, name="side")]
    try:
        for c in cams:
            c.configure()
            c.activate()
        colour, depth, streamed = cams[0].read(), cams[0].read_depth(), cams[1].read()
        assert colour.encoding == "rgb8" and colour.image.shape == (240, 320, 3)
        assert depth is not None and depth.encoding == "32FC1" and depth.image.shape == (240, 320)
        assert streamed.encoding == "32FC1" and np.allclose(streamed.image, depth.image, atol=1e-3)
        assert cams[2].read_depth() is None  # no depth asked for
        # Back-projected through the calibrated geometry, the table's centre lands on the table top.
        geom = camera_geometry(world, "front", 320, 240)
        table = next(c for c in world.scene.containers if c.name == "table")
        from omniact_sim_mujoco.calibration import project

        (u, v), = project(world, "front", [(table.x, table.y, 0.0)], 320, 240)
        mask = np.zeros((240, 320), dtype=bool)
        mask[int(v), int(u)] = True
        pts, _ = _points(geom, depth.image, mask, 1)
        assert np.allclose(pts[0], (table.x, table.y, 0.0), atol=0.01), pts[0]
    finally:
        for c in cams:
            c.shutdown()
        world.close()


@pytest.mark.sim
def test_depth_tier_verifies_white_and_black_objects(episodes: dict[str, Any]) -> None:
    from omniact_sdk.monitors.depth import DepthMonitor
    from omniact_sdk.monitors.fast import FastMonitor

    for name, want in (("bowl_ok", True), ("bowl_removed", False), ("remote_ok", True)):
        task, rec = episodes[name]
        assert rec["label"] is want, name  # the oracle agrees with the case's intent
        ver = DepthMonitor(rec["calibration"]).verify(task, rec["before"], rec["during"], rec["after"])
        assert ver.achieved is want, (name, ver.details)
        # The pixel tier is blind to them (and must still not trip over the depth frames in the set).
        assert FastMonitor(rec["calibration"]).verify(task, rec["before"], rec["during"], rec["after"]).achieved is None
    task, rec = episodes["bowl_ok"]
    no_depth = {c: f for c, f in rec["after"].items() if not c.endswith("_depth")}
    assert DepthMonitor(rec["calibration"]).verify(task, rec["before"], [], no_depth).achieved is None


class _Fixed(Monitor):
    """A tier with a fixed answer (to test the cascade's order, not a monitor)."""

    def __init__(self, name: str, achieved: Any, confidence: str, calls: list[str]) -> None:
        self.name, self.achieved, self.confidence, self.calls = name, achieved, confidence, calls

    def begin(self, task: Any, before: Any) -> Any:
        return NullSession()

    def verify(self, task: Any, before: Any, during: Any, after: Any) -> Verification:
        self.calls.append(self.name)
        return Verification(self.name, Verdict(confidence=self.confidence), self.achieved)  # type: ignore[arg-type]


def test_cascade_asks_by_cost_and_stops_when_sure() -> None:
    from omniact_sdk.monitors.cascade import CascadeMonitor

    task = WatchTask("pick_and_place", {"item_name": "bowl", "source": "table", "target": "tray"})
    calls: list[str] = []
    sure = CascadeMonitor(_Fixed("fast", True, "high", calls), depth=_Fixed("depth", False, "high", calls),
                          learned=_Fixed("learned", True, "high", calls))
    ver = sure.verify(task, {}, [], {})
    assert (ver.achieved, ver.details["decided_by"], calls) == (False, "depth", ["depth"])
    calls.clear()
    blind = CascadeMonitor(_Fixed("fast", None, "low", calls), depth=_Fixed("depth", True, "low", calls),
                           learned=_Fixed("learned", False, "medium", calls))
    ver = blind.verify(task, {}, [], {})
    assert (ver.achieved, ver.details["decided_by"], calls) == (False, "learned", ["depth", "fast", "learned"])


@pytest.mark.sim
def test_learned_tier_judges_achromatic_objects(episodes: dict[str, Any]) -> None:
    pytest.importorskip("torch")
    from omniact_sdk.monitors.learned import CHECKPOINT, LearnedMonitor

    assert CHECKPOINT.stat().st_size < 1_000_000
    # Its accuracy is the benchmark's to measure (benchmarks/results/monitor*.json); here: it judges
    # achromatic objects at all (the pixel tier abstains), consistently and deterministically.
    for name in ("bowl_ok", "bowl_removed", "remote_ok"):
        task, rec = episodes[name]
        mon = LearnedMonitor(rec["calibration"])
        ver = mon.verify(task, rec["before"], rec["during"], rec["after"])
        p = ver.details["p_achieved"]
        assert isinstance(ver.achieved, bool) and 0.0 <= p <= 1.0 and ver.achieved is (p >= 0.5)
        assert ver.verdict.contradicts_requested_action is (not ver.achieved)
        assert mon.verify(task, rec["before"], rec["during"], rec["after"]).details["p_achieved"] == p
    other = WatchTask("navigate_to", {"target_location": "kitchen"})
    assert mon.verify(other, rec["before"], [], rec["after"]).achieved is None


def test_learned_tier_names_its_extra_without_torch(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    from omniact_sdk.monitors.learned import require_torch

    monkeypatch.setitem(sys.modules, "torch", None)
    with pytest.raises(MonitorError, match=r"omniact-sdk\[monitor-learned\]"):
        require_torch()


@pytest.mark.sim
def test_training_command_smoke(tmp_path: Path) -> None:
    """CI trains a few steps only: two episodes, three steps, a checkpoint that loads and judges."""
    pytest.importorskip("torch")
    pytest.importorskip("omniact_sim_mujoco")
    import importlib.util

    spec = importlib.util.spec_from_file_location("monitor_learned", ROOT / "benchmarks" / "monitor_learned.py")
    mod = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    data, ckpt = tmp_path / "data", tmp_path / "m.pt"
    assert mod.main(["generate", "--episodes", "2", "--chunk", "2", "--out", str(data)]) == 0
    assert mod.main(["train", "--data", str(data), "--steps", "3", "--batch", "2", "--out", str(ckpt)]) == 0
    from omniact_sdk.monitors.learned import load_model

    import torch

    net = load_model(ckpt)
    assert torch.load(ckpt, weights_only=True)["meta"]["steps"] == 3
    assert net(torch.zeros(1, 2, 12, 32, 32), torch.zeros(1, 3)).shape == (1,)


@pytest.mark.sim
def test_sim_plugin_calibrates_depth_stream_devices() -> None:
    """A SimCamera with stream = "depth" is its scene camera's depth camera in the hook's calibration."""
    pytest.importorskip("omniact_sim_mujoco")
    from types import SimpleNamespace

    from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig
    from omniact_sim_mujoco.plugin import drivers
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.monitors.calibration import SceneCalibration

    world = SimWorld.tabletop(40002)
    devs = {"cam_front": SimCamera(SimCameraConfig(camera="front"), world=world, name="cam_front"),
            "cam_front_d": SimCamera(SimCameraConfig(camera="front", stream="depth"), world=world, name="cam_front_d")}
    try:
        for d in devs.values():
            d.configure()
        cal = SceneCalibration.load(drivers.omniact_monitor_calibration(SimpleNamespace(devices=devs)))
        assert cal.fixed_cameras() == ["cam_front"] and cal.depth_cameras() == ["cam_front_d"]
        assert {"tray", "basket", "table"} <= set(cal.places)
    finally:
        for d in devs.values():
            d.shutdown()
        world.close()
