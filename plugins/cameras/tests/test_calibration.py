"""Calibration as data: OpenCV calibration files, projection through them
(checked against the simulator's own camera model), and the monitor
calibration a deployment's calibrated cameras hand to the fast monitor
through the ``omniact_monitor_calibration`` hook."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from omniact_cameras.calibration import CameraModel

from .conftest import H, W, sim_camera_model

K = ((600.0, 0.0, 320.0), (0.0, 601.0, 240.0), (0.0, 0.0, 1.0))
CTB = ((1.0, 0.0, 0.0, 0.5), (0.0, -1.0, 0.0, 0.0), (0.0, 0.0, -1.0, 1.0), (0.0, 0.0, 0.0, 1.0))


def test_opencv_file_round_trip(tmp_path: Path) -> None:
    import cv2

    model = CameraModel(width=640, height=480, camera_matrix=K, distortion=(0.1, -0.2, 0.001, 0.0, 0.05),
                        camera_to_base=CTB)
    path = model.save(tmp_path / "front.yaml", avg_reprojection_error=0.21)
    text = path.read_text()
    assert "camera_matrix: !!opencv-matrix" in text and "distortion_coefficients" in text
    assert CameraModel.load(path) == model
    # What any OpenCV program reads from it:
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert fs.getNode("camera_matrix").mat()[1, 1] == 601.0
    assert fs.getNode("avg_reprojection_error").real() == pytest.approx(0.21)
    fs.release()


def test_ros_camera_calibration_file_loads(tmp_path: Path) -> None:
    path = tmp_path / "ros.yaml"
    path.write_text("image_width: 640\nimage_height: 480\ncamera_name: front\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
                    "  data: [500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0]\ndistortion_model: plumb_bob\n"
                    "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, -0.2, 0.0, 0.0, 0.0]\n")
    m = CameraModel.load(path)
    assert (m.fx, m.cx, m.distortion[:2]) == (500.0, 320.0, (0.1, -0.2))


def test_bad_files_and_values_say_what_is_wrong(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no calibration file"):
        CameraModel.load(tmp_path / "missing.yaml")
    (tmp_path / "half.yaml").write_text("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n")
    with pytest.raises(ValueError, match="missing camera_matrix"):
        CameraModel.load(tmp_path / "half.yaml")
    with pytest.raises(ValueError, match="not a rotation"):
        CameraModel(width=640, height=480, camera_matrix=K,
                    camera_to_base=((2, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)))
    with pytest.raises(ValueError, match="4, 5, 8, 12 or 14 coefficients"):
        CameraModel(width=640, height=480, camera_matrix=K, distortion=(0.1, 0.2))
    with pytest.raises(ValueError, match="another aspect ratio"):
        CameraModel(width=640, height=480, camera_matrix=K).scaled(640, 360)
    half = CameraModel(width=640, height=480, camera_matrix=K).scaled(320, 240)
    assert (half.fx, half.cy) == (300.0, 120.0)


@pytest.mark.sim
def test_projection_matches_the_simulators_camera(world: Any) -> None:
    """OpenCV's projection through the calibration lands where MuJoCo renders the point."""
    from omniact_sim_mujoco.calibration import project

    model = sim_camera_model(world, "front")
    pts = [(c.x + sx * c.half_x, c.y + sy * c.half_y, z) for c in world.scene.containers
           for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, 0.1)]
    ours = model.project(pts)
    theirs = project(world, "front", pts, W, H)
    assert all(p is not None for p in ours)
    assert max(abs(a[0] - b[0]) + abs(a[1] - b[1]) for a, b in zip(ours, theirs)) < 0.5  # type: ignore[index]


def _iou(a: Any, b: Any) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


@pytest.mark.sim
def test_the_monitor_gets_regions_from_the_calibration_file(tmp_path: Path, world: Any, mjpeg: Any) -> None:
    """A deployment of stream cameras with an OpenCV calibration file beside it:
    the hook projects the places, and the fast monitor it builds watches the
    regions the simulator itself computes for those containers."""
    from omniact_sim_mujoco.calibration import scene_calibration

    from omniact_sdk.config import load_deployment
    from omniact_sdk.runtime import Runtime

    sim_camera_model(world, "front").save(tmp_path / "front.yaml")
    places = "\n".join(f"{c.name} = {{ x = {c.x}, y = {c.y}, z = {c.floor + c.wall}, half_x = {c.half_x + 0.01}, "
                       f"half_y = {c.half_y + 0.01}, below = {c.floor + c.wall} }}" for c in world.scene.containers)
    (tmp_path / "desk.toml").write_text(f"""
[devices.front]
driver = "cameras.stream"
config = {{ url = "{mjpeg.url}", width = {W}, height = {H} }}

[settings.cameras.views.front]
file = "front.yaml"

[settings.cameras.places]
{places}

[settings.cameras.objects]
pillbox = {{ rgb = [242, 140, 25], aliases = ["pills"] }}
""")
    with Runtime(load_deployment(str(tmp_path / "desk.toml"))) as rt:
        monitor = rt.make_monitor("fast")
    got = monitor.calibration.cameras["front"].regions
    want = scene_calibration(world, ["front"], [], W, H).cameras["front"].regions
    assert set(got) == set(want) and got
    for name in want:
        assert _iou(got[name], want[name]) > 0.9, (name, got[name], want[name])
    assert monitor.calibration.appearance("pills") is not None


def test_scene_settings_errors_name_the_key(tmp_path: Path, mjpeg: Any) -> None:
    from omniact_sdk.config import parse_deployment
    from omniact_sdk.errors import ConfigError
    from omniact_sdk.runtime import Runtime

    base = f'[devices.front]\ndriver = "cameras.stream"\nconfig = {{ url = "{mjpeg.url}", width = {W}, height = {H} }}\n'
    cases = {
        '[settings.cameras.views.front]\nfile = "nope.yaml"\n': r"settings\.cameras\.views\.front: no calibration file",
        '[settings.cameras.views.side]\nrole = "fixed"\n': r"views\.side: no device 'side'",
        '[settings.cameras.views.front]\nfocal = 3\n': r"settings\.cameras\.views\.front\.focal: unknown key",
        '[settings.cameras.views.front]\nrole = "fixed"\n': r"views\.front: no calibration",
        ('[settings.cameras.views.front]\nintrinsics = { fx = 300, fy = 300, cx = 160, cy = 120 }\n'
         '[settings.cameras.places]\ntray = { x = 0.5, y = 0.0 }\n'): r"only be found .* with camera_to_base",
    }
    for extra, message in cases.items():
        with Runtime(parse_deployment(base + extra)) as rt:
            with pytest.raises(ConfigError, match=message):
                rt.monitor_calibration()


def test_inline_calibration_and_wrist_view(mjpeg: Any) -> None:
    from omniact_sdk.config import parse_deployment
    from omniact_sdk.runtime import Runtime

    ctb = "[[1, 0, 0, 0.5], [0, -1, 0, 0.0], [0, 0, -1, 1.0], [0, 0, 0, 1]]"
    dep = parse_deployment(f"""
[devices.front]
driver = "cameras.stream"
config = {{ url = "{mjpeg.url}", width = {W}, height = {H} }}
[devices.wrist]
driver = "cameras.stream"
config = {{ url = "{mjpeg.url}", width = {W}, height = {H} }}
[settings.cameras.views.front]
intrinsics = {{ fx = 300, fy = 300, cx = 160, cy = 120 }}
camera_to_base = {ctb}
[settings.cameras.views.wrist]
role = "wrist"
[settings.calibrated_grasp]
places = {{ tray = {{ x = 0.5, y = 0.0, z = 0.0, radius = 0.1 }}, far = {{ x = 9.0, y = 0.0, z = 0.0 }} }}
""")
    with Runtime(dep) as rt:
        cal = rt.monitor_calibration()
    front = cal["cameras"]["front"]["regions"]
    # Straight down from 1 m: the tray's disc (r 0.1) on the optical axis; its widest is at its top (0.09 m up).
    half = 0.1 * 300 / (1.0 - 0.09)
    assert front["tray"] == pytest.approx([0.5 - half / 320, 0.5 - half / 240, 0.5 + half / 320, 0.5 + half / 240],
                                          abs=0.002)
    assert "far" not in front  # out of view
    assert cal["cameras"]["wrist"] == {"role": "wrist", "regions": {"gripper": [0.3, 0.45, 0.7, 1.0]}}
