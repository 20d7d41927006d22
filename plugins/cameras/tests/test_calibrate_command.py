"""``omniact calibrate`` on views of a board seen through a known camera: the
board is printed (rendered flat), then imaged through a pinhole with known
intrinsics and known poses; OpenCV must find the same camera again."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from omniact_cameras.calibration import CameraModel

WIDTH, HEIGHT = 640, 480
TRUE_K = ((520.0, 0.0, 322.0), (0.0, 518.0, 236.0), (0.0, 0.0, 1.0))
PPM = 3000.0  # texture pixels per metre of the printed board
MARGIN = 0.02  # white paper around the board, metres


def _rot(ax: float, ay: float, az: float = 0.0) -> Any:
    import cv2
    import numpy as np

    return cv2.Rodrigues(np.array([ax, ay, az]))[0]


def _texture(kind: str) -> tuple[Any, float]:
    """The printed board (grey) and where the board frame's origin sits on it (metres from its top-left)."""
    import cv2
    import numpy as np

    if kind == "checkerboard":
        cols, rows, sq = 9, 6, 0.025
        w, h = (cols + 1) * sq, (rows + 1) * sq
        img = np.full((int((h + 2 * MARGIN) * PPM), int((w + 2 * MARGIN) * PPM)), 255, np.uint8)
        for r in range(rows + 1):
            for c in range(cols + 1):
                if (r + c) % 2 == 0:
                    x0, y0 = int((MARGIN + c * sq) * PPM), int((MARGIN + r * sq) * PPM)
                    img[y0:int(y0 + sq * PPM), x0:int(x0 + sq * PPM)] = 0
        return img, MARGIN + sq  # the object points start at the first inner corner
    from omniact_cameras.boards import Board

    board = Board(kind="charuco", cols=7, rows=5, square=0.03, marker=0.022).charuco()
    size = (int(7 * 0.03 * PPM), int(5 * 0.03 * PPM))
    printed = board.generateImage(size, marginSize=0)  # type: ignore[attr-defined]
    m = int(MARGIN * PPM)
    return cv2.copyMakeBorder(printed, m, m, m, m, cv2.BORDER_CONSTANT, value=255), MARGIN  # origin: board corner


def _view(kind: str, board_to_camera: Any) -> Any:
    """The board imaged by the true camera at ``board_to_camera`` (4x4)."""
    import cv2
    import numpy as np

    tex, origin = _texture(kind)
    r, t = board_to_camera[:3, :3], board_to_camera[:3, 3]
    plane_to_image = np.asarray(TRUE_K) @ np.column_stack([r[:, 0], r[:, 1], t])
    tex_to_plane = np.array([[1 / PPM, 0, -origin], [0, 1 / PPM, -origin], [0, 0, 1]])
    grey = cv2.warpPerspective(tex, plane_to_image @ tex_to_plane, (WIDTH, HEIGHT), flags=cv2.INTER_AREA,
                               borderValue=200)
    return cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB)


def _poses(n: int) -> list[Any]:
    import numpy as np

    out = []
    for i in range(n):
        a = 2 * math.pi * i / n
        m = np.eye(4)
        m[:3, :3] = _rot(0.45 * math.cos(a), 0.45 * math.sin(a), 0.1 * i)
        m[:3, 3] = (-0.11 + 0.03 * math.cos(a), -0.07 + 0.03 * math.sin(a), 0.42 + 0.02 * (i % 3))
        out.append(m)
    return out


def _write_views(folder: Path, kind: str, n: int = 12) -> list[Path]:
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, pose in enumerate(_poses(n)):
        p = folder / f"view{i:02d}.png"
        cv2.imwrite(str(p), cv2.cvtColor(_view(kind, pose), cv2.COLOR_RGB2BGR))
        paths.append(p)
    return paths


def _cli(*argv: str) -> int:
    from omniact_sdk.cli import main

    return main(["calibrate", *argv])


def _close_to_truth(model: CameraModel) -> None:
    assert (model.width, model.height) == (WIDTH, HEIGHT)
    assert model.fx == pytest.approx(TRUE_K[0][0], rel=0.02) and model.fy == pytest.approx(TRUE_K[1][1], rel=0.02)
    assert model.cx == pytest.approx(TRUE_K[0][2], abs=6) and model.cy == pytest.approx(TRUE_K[1][2], abs=6)


def test_checkerboard_images(tmp_path: Path, capsys: Any) -> None:
    _write_views(tmp_path / "shots", "checkerboard")
    out = tmp_path / "front.yaml"
    assert _cli("--images", str(tmp_path / "shots" / "*.png"), "--cols", "9", "--rows", "6", "--square", "0.025",
                "--out", str(out)) == 0
    assert "board (checkerboard 9x6 inner corners, 25 mm squares) found in 12 of 12 images" in capsys.readouterr().out
    _close_to_truth(CameraModel.load(out))


def test_charuco_with_camera_to_base(tmp_path: Path) -> None:
    """The first view's board lies at a known pose in the base frame: the file
    gets the camera's pose in that frame too."""
    import numpy as np

    from omniact_cameras.boards import pose_matrix

    _write_views(tmp_path / "shots", "charuco")
    board_to_base_v = [0.45, -0.12, 0.0, 0.0, 0.0, math.pi / 2]
    true_ctb = pose_matrix(board_to_base_v) @ np.linalg.inv(_poses(12)[0])
    out = tmp_path / "front.yaml"
    assert _cli("--images", str(tmp_path / "shots" / "*.png"), "--board", "charuco", "--cols", "7", "--rows", "5",
                "--square", "0.03", "--marker", "0.022", "--board-to-base", *map(str, board_to_base_v),
                "--out", str(out)) == 0
    model = CameraModel.load(out)
    _close_to_truth(model)
    got = np.asarray(model.camera_to_base)
    assert np.abs(got[:3, 3] - true_ctb[:3, 3]).max() < 0.01  # metres
    angle = math.degrees(math.acos(min(1.0, (np.trace(got[:3, :3].T @ true_ctb[:3, :3]) - 1) / 2)))
    assert angle < 1.0


def test_live_capture_through_the_deployments_camera(tmp_path: Path) -> None:
    """--config/--camera reads the camera through its driver (cameras.uvc on a
    recording of the board being moved about)."""
    import cv2

    video = tmp_path / "board.avi"
    rec = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (WIDTH, HEIGHT))
    for pose in _poses(10):
        frame = cv2.cvtColor(_view("checkerboard", pose), cv2.COLOR_RGB2BGR)
        for _ in range(2):
            rec.write(frame)
    rec.release()
    (tmp_path / "desk.toml").write_text(f'[devices.front]\ndriver = "cameras.uvc"\n'
                                        f'config = {{ device = "{video}", width = {WIDTH}, height = {HEIGHT}, '
                                        f'fps = 10, freeze_after_s = 0 }}\n')
    out = tmp_path / "front.yaml"
    assert _cli("--config", str(tmp_path / "desk.toml"), "--camera", "front", "--views", "8", "--interval", "0.15",
                "--timeout", "30", "--out", str(out)) == 0
    _close_to_truth(CameraModel.load(out))


def test_clear_errors(tmp_path: Path, capsys: Any) -> None:
    assert _cli("--images", str(tmp_path / "*.png"), "--out", str(tmp_path / "x.yaml")) == 2
    assert "no images match" in capsys.readouterr().err
    assert _cli("--board", "charuco", "--images", "x.png", "--out", "x.yaml") == 2
    assert "needs marker" in capsys.readouterr().err
    _write_views(tmp_path / "few", "checkerboard", n=2)
    assert _cli("--images", str(tmp_path / "few" / "*.png"), "--out", str(tmp_path / "x.yaml")) == 2
    assert "at least 3 views" in capsys.readouterr().err
    assert _cli("--out", "x.yaml") == 2
    assert "give either --images, or --config and --camera" in capsys.readouterr().err
