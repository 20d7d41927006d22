"""The fast tier's depth watch on synthetic depth frames: a fixed depth camera
looking straight down at a table with a source and a target place, and a
wrist depth camera whose gripper region sees the held object. No colour, so
a white object is watched like any other; without depth the hue watch runs."""

from __future__ import annotations

from typing import Any, Optional

import pytest

np = pytest.importorskip("numpy")

from omniact_sdk.hal.camera import Frame  # noqa: E402
from omniact_sdk.monitors.base import WatchTask  # noqa: E402

W, H, F = 64, 48, 40.0  # the fixed camera: 1 m above the table, 40 px focal length -> 2.5 cm per pixel
SOURCE = {"min": [-0.5, -0.3, 0.0], "max": [-0.05, 0.3, 0.1]}  # left of the image centre
TARGET = {"min": [0.1, -0.3, 0.0], "max": [0.5, 0.3, 0.1]}  # right of it
CAL = {"cameras": {"front": {"role": "fixed", "regions": {}},
                   "front_depth": {"role": "depth", "geometry": {
                       "width": W, "height": H, "camera_matrix": [[F, 0, W / 2], [0, F, H / 2], [0, 0, 1]],
                       "camera_to_world": [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 1.0], [0, 0, 0, 1]]}},
                   "wrist_depth": {"role": "wrist", "regions": {"gripper": [0.3, 0.45, 0.7, 1.0]}}},
       "objects": {"bowl": {"rgb": [240, 240, 240]}, "pillbox": {"rgb": [242, 140, 25]}},
       "places": {"tray": SOURCE, "basket": TARGET}}
TASK = WatchTask("pick_and_place", {"item_name": "bowl", "source": "tray", "target": "basket"})


def _u(x: float) -> int:
    """Image column of world x on the table (the camera looks straight down)."""
    return int(W / 2 + F * x)


def _fixed(obj_x: Optional[float], height: float = 0.04) -> Any:
    """The fixed view: the table 1 m away, a 10 cm wide object of ``height`` centred at ``obj_x``."""
    d = np.full((H, W), 1.0, dtype=np.float32)
    if obj_x is not None:
        d[H // 2 - 2:H // 2 + 2, _u(obj_x - 0.05):_u(obj_x + 0.05)] = 1.0 - height
    return d


def _wrist(obj_m: Optional[float], scene_m: float = 0.35, tilt_m: float = 0.0) -> Any:
    """The wrist view: the scene ``scene_m`` away, the held object at ``obj_m`` filling the gripper region
    (``tilt_m``: its left 40% nearer and the rest farther by that much: a median move away, as a slip)."""
    d = np.full((48, 64), scene_m, dtype=np.float32)
    if obj_m is not None:
        d[24:, 20:44] = obj_m
        d[24:, 20:30] -= tilt_m
        d[24:, 30:44] += tilt_m
    return d


def _frames(t: float, fixed: Any, wrist: Any) -> dict[str, Any]:
    return {"front_depth": Frame(image=fixed, timestamp=t, camera="front_depth", sim_time=t, encoding="32FC1"),
            "wrist_depth": Frame(image=wrist, timestamp=t, camera="wrist_depth", sim_time=t, encoding="32FC1")}


def _run(steps: list[tuple[Optional[float], Any]], **options: Any) -> tuple[Any, Optional[Any]]:
    """Feeds (object x in the fixed view, wrist frame) samples 100 ms apart; returns (watch, first anomaly)."""
    from omniact_sdk.monitors.fast import FastMonitor

    mon = FastMonitor(CAL, **options)
    watch = mon.begin(TASK, _frames(0.0, _fixed(-0.3), _wrist(None)))
    for i, (x, wrist) in enumerate(steps):
        found = watch.check(_frames(0.1 * (i + 1), _fixed(x), wrist))
        if found is not None:
            return watch, found
    return watch, None


#: Grasped at the source (the table close under the object), lifted, carried.
PICK = [(-0.3, _wrist(0.06, scene_m=0.10))] * 3 + [(None, _wrist(0.06, scene_m=0.2)), (None, _wrist(0.06)),
                                                    (None, _wrist(0.06))]


def test_white_object_is_watched_by_depth_and_a_slip_halts_at_once() -> None:
    from omniact_sdk.monitors.fast.depth_watch import DepthWatch

    watch, found = _run(PICK + [(None, _wrist(0.07))])  # 1 cm farther in 100 ms: falling out of the grip
    assert isinstance(watch, DepthWatch)
    assert found is not None and found.kind == "object_lost" and "slipping" in found.message
    assert found.evidence["lifted"] and not found.evidence["put_down"]


def test_removed_object_is_lost_once_it_rode_along() -> None:
    # Taken in the lift, one sample after it rose with the gripper (the scene receded, the object stayed).
    _, found = _run(PICK[:4] + [(None, _wrist(None, scene_m=0.25))])
    assert found is not None and found.kind == "object_lost"


def test_what_the_open_fingers_hover_over_is_not_lost_when_the_arm_moves_on() -> None:
    # Above a pillbox in its tray the arm pauses (the box sits still between the open fingers for a few
    # samples), then moves on: the box leaves the view as a held object would if taken, but it never rode
    # along, so nothing was lost. (The price: an object taken at the grasp, before the lift, is left to the
    # verification after the call.)
    hover = [(-0.3, _wrist(0.09, scene_m=0.18))] * 3
    _, found = _run(hover + [(-0.3, _wrist(None, scene_m=0.18)), (-0.3, _wrist(None, scene_m=0.18))])
    assert found is None, found


def test_nominal_pick_with_a_tilt_and_a_release_in_the_target_is_quiet() -> None:
    steps = PICK + [(None, _wrist(0.06, tilt_m=0.006)),  # tilts in the grip: part nearer, part farther
                    (None, _wrist(0.06)),
                    (0.3, _wrist(0.06, scene_m=0.2)),  # lowered into the target: put down
                    (0.3, _wrist(0.06, scene_m=0.12)),
                    (0.3, _wrist(0.10, scene_m=0.15)),  # released: the camera rises away from it
                    (0.3, _wrist(None, scene_m=0.3))]
    watch, found = _run(steps)
    assert found is None, found
    assert watch.evidence["put_down"] is True


def test_something_swept_past_the_fingers_is_not_held() -> None:
    # On the way to the object, another one passes under the open fingers: there for one sample, then gone.
    _, found = _run([(-0.3, _wrist(None)), (-0.3, _wrist(0.1)), (-0.3, _wrist(None)), (-0.3, _wrist(None))])
    assert found is None


def test_drop_beside_the_target_is_not_a_put_down() -> None:
    # The object falls onto the table between the places: new surface, but outside the target's volume.
    _, found = _run(PICK + [(0.0, _wrist(0.2))])
    assert found is not None and found.kind == "object_lost"


def test_displaced_before_the_grasp() -> None:
    _, found = _run([(-0.3, _wrist(None)), (-0.15, _wrist(None))])  # pushed 15 cm inside the tray
    assert found is not None and found.kind == "object_displaced"
    _, quiet = _run([(-0.3, _wrist(None)), (-0.3, _wrist(None))])
    assert quiet is None


def test_hue_watch_without_depth_and_when_asked() -> None:
    from omniact_sdk.monitors.fast import FastMonitor
    from omniact_sdk.monitors.fast.depth_watch import DepthWatch
    from omniact_sdk.monitors.fast.watch import StallWatch

    colour = {"front": Frame(image=np.full((48, 64, 3), 200, dtype=np.uint8), timestamp=0.0, camera="front")}
    assert isinstance(FastMonitor(CAL).begin(TASK, colour), StallWatch)  # a white bowl, no depth: stalls only
    both = {**colour, **_frames(0.0, _fixed(-0.3), _wrist(None))}
    assert isinstance(FastMonitor(CAL).begin(TASK, both), DepthWatch)
    assert isinstance(FastMonitor(CAL, watch="hue").begin(TASK, both), StallWatch)
    # A coloured object the colour model cannot find at the start is still reported missing.
    pill = WatchTask("pick_and_place", {"item_name": "pillbox", "source": "tray", "target": "basket"})
    found = FastMonitor(CAL).begin(pill, both).check(both)
    assert found is not None and found.kind == "object_missing"


def test_check_is_quick_on_full_size_frames() -> None:
    import time

    from omniact_sdk.monitors.fast import FastMonitor

    big = {k: dict(v) for k, v in CAL["cameras"].items()}
    big["front_depth"]["geometry"] = {**big["front_depth"]["geometry"], "width": 320, "height": 240,
                                      "camera_matrix": [[200, 0, 160], [0, 200, 120], [0, 0, 1]]}
    mon = FastMonitor({**CAL, "cameras": big})
    fixed = np.full((240, 320), 1.0, dtype=np.float32)
    wrist = np.full((240, 320), 0.35, dtype=np.float32)
    wrist[120:, 100:220] = 0.06
    frames = _frames(0.0, fixed, wrist)
    watch = mon.begin(TASK, frames)
    watch.check(_frames(0.1, fixed, wrist))
    t0 = time.perf_counter()
    for i in range(20):
        watch.check(_frames(0.2 + 0.1 * i, fixed, wrist))
    assert (time.perf_counter() - t0) / 20 < 0.05  # a few ms each (timed in the benchmark); a loose bound here


@pytest.mark.sim
def test_sim_plugin_calibrates_a_wrist_depth_stream_for_the_watch() -> None:
    pytest.importorskip("omniact_sim_mujoco")
    from types import SimpleNamespace

    from omniact_sim_mujoco.drivers import SimCamera, SimCameraConfig
    from omniact_sim_mujoco.plugin import drivers
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.monitors.calibration import SceneCalibration

    world = SimWorld.tabletop(40001)
    specs = (("front", "front", "rgb"), ("front_depth", "front", "depth"), ("wrist", "wrist", "rgb"),
             ("wrist_depth", "wrist", "depth"))
    cams = {n: SimCamera(SimCameraConfig(camera=c, stream=s), world=world, name=n) for n, c, s in specs}
    try:
        for c in cams.values():
            c.configure()
        cal = SceneCalibration.load(drivers.omniact_monitor_calibration(SimpleNamespace(devices=cams)))
        assert cal.depth_cameras() == ["front_depth"] and set(cal.wrist_cameras()) == {"wrist", "wrist_depth"}
        assert "gripper" in cal.cameras["wrist_depth"].regions
    finally:
        for c in cams.values():
            c.shutdown()
        world.close()
