"""The OpenCV tier on rendered MuJoCo frames (captured episodes, no oracle
reaches the monitor), its verdict schema, calibration and plugin factory."""

from __future__ import annotations

import json
import os
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from omniact_sdk.monitors.base import MonitorError, WatchTask  # noqa: E402


def _trial(**kw: Any) -> Any:
    from omniact_bench.benchmarks.monitor_cases import Trial

    base: dict[str, Any] = dict(id="t", seed=5, item="pillbox", source="tray", target="basket")
    base.update(kw)
    return Trial(**base)


def _run(trial: Any) -> dict[str, Any]:
    pytest.importorskip("omniact_sim_mujoco")
    from omniact_bench.benchmarks.sim_trials import run_offline_trial

    return run_offline_trial(trial, ["front", "side", "wrist"], 320, 240)


def _verify(r: dict[str, Any], trial: Any) -> Any:
    from omniact_sdk.monitors.fast import FastMonitor

    task = WatchTask("pick_and_place", {"item_name": trial.item, "source": trial.source, "target": trial.target})
    return FastMonitor(r["calibration"]).verify(task, r["before"], r["during"], r["after"])


@pytest.mark.sim
def test_success_and_removal_are_told_apart() -> None:
    ok_trial = _trial()
    ok = _run(ok_trial)
    assert ok["label"] is True
    ver = _verify(ok, ok_trial)
    assert ver.achieved is True and ver.verdict.state_update == "The pillbox moved from the tray into the basket."
    assert ver.verdict.objects_moved_or_removed[0].to == "basket"

    gone_trial = _trial(perturbation={"kind": "remove_object"})
    gone = _run(gone_trial)
    assert gone["label"] is False
    ver = _verify(gone, gone_trial)
    assert ver.achieved is False and ver.verdict.contradicts_requested_action
    assert "not visible in the basket" in ver.verdict.state_update


@pytest.mark.sim
def test_missing_object_is_an_anomaly_at_once_and_under_dim_noisy_light() -> None:
    from omniact_sdk.monitors.fast import FastMonitor

    trial = _trial(item="cup", source="table", perturbation={"kind": "missing_at_start", "target": "cup"},
                   lighting=0.6, camera_noise=10)
    r = _run(trial)
    task = WatchTask("pick_and_place", {"item_name": "cup", "source": "table", "target": "basket"})
    session = FastMonitor(r["calibration"]).begin(task, r["before"])
    anomaly = session.check(r["after"])
    assert anomaly is not None and anomaly.kind == "object_missing"
    assert _verify(r, trial).achieved is False


def test_verdict_schema_has_the_paper_keys() -> None:
    from omniact_sdk.monitors.verdict import VERDICT_KEYS, Verdict, VerdictParseError, parse_verdict

    v = Verdict(state_update="x")
    assert tuple(v.as_dict()) == VERDICT_KEYS
    assert parse_verdict('{"observed_changes": "one change", "confidence": "HIGH"}').observed_changes == ["one change"]
    with pytest.raises(VerdictParseError, match="not valid JSON"):
        parse_verdict("{not json}")
    with pytest.raises(VerdictParseError, match="unexpected|Extra inputs"):
        parse_verdict('{"verdict": "ok"}')


def test_calibration_from_json_and_bad_regions(tmp_path: Any) -> None:
    from omniact_sdk.monitors.calibration import SceneCalibration

    path = tmp_path / "cal.json"
    path.write_text(json.dumps({"cameras": {"front": {"regions": {"tray": [0.1, 0.5, 0.4, 0.7]}}},
                                "objects": {"pillbox": {"rgb": [242, 140, 25], "aliases": ["pills"]}}}))
    cal = SceneCalibration.load(str(path))
    assert cal.cameras["front"].pixels("tray", 320, 240) == (32, 120, 128, 168)
    assert cal.appearance("Pills") is not None and cal.appearance("the pillboxes") is not None
    with pytest.raises(ValueError, match="need 0 <= x0 < x1"):
        SceneCalibration.load({"cameras": {"front": {"regions": {"tray": [0.5, 0.5, 0.4, 0.7]}}}})


def test_monitors_are_plugins_with_helpful_errors() -> None:
    import sys

    from omniact_sdk.plugins import PluginHost

    monitors = PluginHost(autoload=False).monitors()
    assert {"fast", "vlm", "cascade"} <= set(monitors)
    with pytest.raises(MonitorError, match="needs a scene calibration"):
        monitors["fast"]()
    with pytest.raises(MonitorError, match="needs fast ="):
        monitors["cascade"]()
    vlm = monitors["vlm"](base_url="http://127.0.0.1:1/v1", model="m")
    assert vlm.client.url == "http://127.0.0.1:1/v1/chat/completions"
    assert "omniact_sdk.monitors.fast" not in sys.modules or "cv2" in sys.modules  # cv2 only with the fast tier


def test_achromatic_objects_are_not_judged_by_colour():
    """White bowls cannot be told from a light table by colour: the fast tier
    must say it cannot verify (achieved None) and only watch for stalls, rather
    than report the bowl missing and halt a healthy pick."""
    import numpy as np

    from omniact_sdk.hal.camera import Frame
    from omniact_sdk.monitors.base import WatchTask
    from omniact_sdk.monitors.fast import FastMonitor

    cal = {"cameras": {"front": {"role": "fixed", "regions": {"table": [0.1, 0.1, 0.5, 0.5],
                                                              "basket": [0.5, 0.5, 0.9, 0.9]}}},
           "objects": {"bowl": {"rgb": [240, 240, 240]}, "pillbox": {"rgb": [242, 140, 25]}}}
    mon = FastMonitor(calibration=cal)
    img = np.full((120, 160, 3), 200, dtype=np.uint8)
    frames = {"front": Frame(image=img, timestamp=0.0, camera="front", seq=1)}
    bowl = WatchTask(skill="pick_and_place", parameters={"item_name": "bowl", "source": "table", "target": "basket"})
    assert mon.colour_blind(bowl)
    assert mon.begin(bowl, frames).check(frames) is None  # no "object missing" alarm
    ver = mon.verify(bowl, frames, [], frames)
    assert ver.achieved is None and "cannot verify" in ver.verdict.state_update
    pill = WatchTask(skill="pick_and_place", parameters={"item_name": "pillbox", "source": "table", "target": "basket"})
    assert not mon.colour_blind(pill)
    assert mon.verify(pill, frames, [], frames).achieved is False  # coloured and not there: a real failure
