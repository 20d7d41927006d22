"""Camera calibration with a printed board (OpenCV): a checkerboard or a
ChArUco board is found in each view, ``cv2.calibrateCamera`` gives the
intrinsics and distortion, and one view of the board at a known pose in the
robot's base frame gives ``camera_to_base`` (``cv2.solvePnP``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Optional, Sequence

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .calibration import CameraModel

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Board", "BoardView", "CalibrationResult", "calibrate", "camera_to_base", "detect", "pose_matrix"]


class Board(BaseModel):
    """``checkerboard``: ``cols`` x ``rows`` inner corners. ``charuco``:
    ``cols`` x ``rows`` squares with ArUco markers of side ``marker`` from
    ``dictionary``. Sizes in metres."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["checkerboard", "charuco"] = "checkerboard"
    cols: int = Field(default=9, ge=2, le=64)
    rows: int = Field(default=6, ge=2, le=64)
    square: float = Field(default=0.025, gt=0, description="square side, metres")
    marker: Optional[float] = Field(default=None, gt=0, description="ChArUco marker side, metres")
    dictionary: str = Field(default="DICT_4X4_50", description="ChArUco marker dictionary (cv2.aruco.DICT_*)")

    @model_validator(mode="after")
    def _charuco(self) -> "Board":
        if self.kind == "charuco":
            if self.marker is None:
                raise ValueError("a ChArUco board needs marker (the marker side, metres)")
            if self.marker >= self.square:
                raise ValueError("the ChArUco marker must be smaller than the square")
        return self

    def describe(self) -> str:
        if self.kind == "checkerboard":
            return f"checkerboard {self.cols}x{self.rows} inner corners, {self.square * 1000:g} mm squares"
        return (f"ChArUco {self.cols}x{self.rows} squares, {self.square * 1000:g} mm squares, "
                f"{(self.marker or 0) * 1000:g} mm markers, {self.dictionary}")

    def charuco(self) -> object:
        import cv2

        name = self.dictionary if self.dictionary.startswith("DICT_") else f"DICT_{self.dictionary}"
        code = getattr(cv2.aruco, name, None)
        if code is None:
            raise ValueError(f"unknown ArUco dictionary {self.dictionary!r} (e.g. DICT_4X4_50, DICT_5X5_100)")
        return cv2.aruco.CharucoBoard((self.cols, self.rows), self.square, self.marker,
                                      cv2.aruco.getPredefinedDictionary(code))

    def object_points(self) -> "np.ndarray":
        import numpy as np

        grid = np.zeros((self.rows * self.cols, 3), np.float32)
        grid[:, :2] = np.mgrid[0:self.cols, 0:self.rows].T.reshape(-1, 2) * self.square
        return grid


@dataclass(frozen=True)
class BoardView:
    """The board found in one image: matching 3-D board points and pixels."""

    object_points: "np.ndarray"  # N x 3, metres, board frame
    image_points: "np.ndarray"  # N x 2, pixels


def detect(board: Board, image: "np.ndarray") -> Optional[BoardView]:
    """The board in an RGB (or grey) image, or None when it is not (fully) seen."""
    import cv2
    import numpy as np

    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    if board.kind == "checkerboard":
        found, corners = cv2.findChessboardCornersSB(grey, (board.cols, board.rows), flags=cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not found:
            return None
        return BoardView(board.object_points(), corners.reshape(-1, 2).astype(np.float32))
    ch = board.charuco()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(ch).detectBoard(grey)
    if ids is None or len(ids) < 6:  # too few corners to constrain a view
        return None
    obj, img = ch.matchImagePoints(corners, ids)  # type: ignore[attr-defined]
    return BoardView(obj.reshape(-1, 3).astype(np.float32), img.reshape(-1, 2).astype(np.float32))


@dataclass(frozen=True)
class CalibrationResult:
    model: CameraModel
    rms: float  # reprojection error, pixels
    views: int


def calibrate(board: Board, views: Sequence[BoardView], width: int, height: int) -> CalibrationResult:
    """Intrinsics and distortion from several views of the board."""
    import cv2
    import numpy as np

    if len(views) < 3:
        raise ValueError(f"calibration needs the board in at least 3 views (better 10-20, tilted and at the "
                         f"image edges); got {len(views)}")
    rms, k, dist, _, _ = cv2.calibrateCamera([v.object_points for v in views], [v.image_points for v in views],
                                             (width, height), None, None)
    model = CameraModel(width=width, height=height, camera_matrix=tuple(tuple(float(x) for x in row) for row in k),
                        distortion=tuple(float(x) for x in np.asarray(dist).reshape(-1)[:5]))
    return CalibrationResult(model, float(rms), len(views))


def board_to_camera(model: CameraModel, view: BoardView) -> "np.ndarray":
    """4x4 pose of the board in the camera frame."""
    import cv2
    import numpy as np

    ok, rvec, tvec = cv2.solvePnP(view.object_points, view.image_points, np.asarray(model.camera_matrix),
                                  np.asarray(model.distortion) if model.distortion else None)
    if not ok:
        raise ValueError("cannot find the board's pose in this view")
    m = np.eye(4)
    m[:3, :3], _ = cv2.Rodrigues(rvec)
    m[:3, 3] = tvec.reshape(3)
    return m


def pose_matrix(values: Sequence[float]) -> "np.ndarray":
    """4x4 from ``x y z rx ry rz`` (metres, rotation vector in radians, as a UR
    teach pendant shows a pose) or from 16 row-major numbers."""
    import cv2
    import numpy as np

    v = [float(x) for x in values]
    if len(v) == 16:
        return np.asarray(v).reshape(4, 4)
    if len(v) != 6:
        raise ValueError(f"a pose is x y z rx ry rz (6 numbers) or a 4x4 matrix (16 numbers); got {len(v)}")
    m = np.eye(4)
    m[:3, :3], _ = cv2.Rodrigues(np.asarray(v[3:]))
    m[:3, 3] = v[:3]
    return m


def camera_to_base(model: CameraModel, view: BoardView, board_to_base: "np.ndarray") -> CameraModel:
    """``model`` with ``camera_to_base`` from one view of the board lying at a
    known pose in the base frame (its origin is the first inner corner)."""
    import numpy as np

    ctb = np.asarray(board_to_base, dtype=float) @ np.linalg.inv(board_to_camera(model, view))
    return CameraModel.model_validate({**model.model_dump(), "camera_to_base": ctb.tolist()})
