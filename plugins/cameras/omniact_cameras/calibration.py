"""A camera's calibration as data: intrinsics, distortion and the
camera-to-base transform, stored in OpenCV's calibration file format
(``cv::FileStorage`` YAML, what OpenCV's calibration sample and
``omniact calibrate`` write)::

    %YAML 1.2
    ---
    image_width: 640
    image_height: 480
    camera_matrix: !!opencv-matrix
       rows: 3
       cols: 3
       dt: d
       data: [ 600., 0., 320., 0., 600., 240., 0., 0., 1. ]
    distortion_coefficients: !!opencv-matrix
       rows: 1
       cols: 5
       dt: d
       data: [ 0.1, -0.25, 0., 0., 0. ]
    camera_to_base: !!opencv-matrix      # optional: 4x4, metres, camera frame -> robot base frame
       rows: 4
       cols: 4
       dt: d
       data: [ ... ]

ROS ``camera_calibration`` files (plain ``rows/cols/data`` maps) load too. The
camera frame is OpenCV's: x right, y down, z forward along the optical axis.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

if TYPE_CHECKING:
    import numpy as np

__all__ = ["CameraModel"]

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
Matrix4 = tuple[tuple[float, float, float, float], ...]


class CameraModel(BaseModel):
    """Pinhole model with OpenCV distortion, at the image size it was measured at."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    width: int = Field(gt=0, description="image width the intrinsics are for")
    height: int = Field(gt=0)
    camera_matrix: Matrix3
    distortion: tuple[float, ...] = Field(default=(), description="k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]]")
    camera_to_base: Optional[Matrix4] = Field(default=None, description="4x4 rigid transform, metres")

    @field_validator("distortion")
    @classmethod
    def _dist_len(cls, d: tuple[float, ...]) -> tuple[float, ...]:
        if len(d) not in (0, 4, 5, 8, 12, 14):
            raise ValueError(f"distortion has 4, 5, 8, 12 or 14 coefficients (OpenCV), got {len(d)}")
        return d

    @field_validator("camera_to_base")
    @classmethod
    def _rigid(cls, m: Optional[Matrix4]) -> Optional[Matrix4]:
        if m is None:
            return m
        import numpy as np

        a = np.asarray(m, dtype=float)
        if a.shape != (4, 4) or not np.allclose(a[3], (0, 0, 0, 1)):
            raise ValueError("camera_to_base must be 4x4 with the last row [0, 0, 0, 1]")
        r = a[:3, :3]
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-3) or np.linalg.det(r) < 0:
            raise ValueError("camera_to_base: the rotation part is not a rotation (orthonormal, det +1)")
        return m

    @model_validator(mode="after")
    def _positive_focal(self) -> "CameraModel":
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"camera_matrix: fx and fy must be positive, got {self.fx}, {self.fy}")
        return self

    # -- views -------------------------------------------------------------------
    @property
    def fx(self) -> float:
        return float(self.camera_matrix[0][0])

    @property
    def fy(self) -> float:
        return float(self.camera_matrix[1][1])

    @property
    def cx(self) -> float:
        return float(self.camera_matrix[0][2])

    @property
    def cy(self) -> float:
        return float(self.camera_matrix[1][2])

    def intrinsics(self) -> dict[str, float]:
        """``{fx, fy, cx, cy}``, the shape ``[settings.calibrated_grasp] intrinsics`` takes."""
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}

    def scaled(self, width: int, height: int) -> "CameraModel":
        """The same camera at another resolution of the same aspect ratio (a mode
        of the sensor, not a crop); distortion is resolution-independent."""
        if (width, height) == (self.width, self.height):
            return self
        sx, sy = width / self.width, height / self.height
        if abs(sx - sy) > 0.01 * max(sx, sy):
            raise ValueError(f"the calibration is for {self.width}x{self.height}; {width}x{height} has another "
                             "aspect ratio (a crop): calibrate at that resolution")
        k = self.camera_matrix
        m = ((k[0][0] * sx, k[0][1] * sx, k[0][2] * sx), (0.0, k[1][1] * sy, k[1][2] * sy), (0.0, 0.0, 1.0))
        return self.model_copy(update={"width": width, "height": height, "camera_matrix": m})

    def project(self, points_base: Sequence[Sequence[float]]) -> list[Optional[tuple[float, float]]]:
        """Pixels of points given in the robot base frame (None: behind the camera)."""
        import cv2
        import numpy as np

        if self.camera_to_base is None:
            raise ValueError("projecting base-frame points needs camera_to_base in the calibration")
        base_to_cam = np.linalg.inv(np.asarray(self.camera_to_base, dtype=float))
        pts = np.asarray(points_base, dtype=float).reshape(-1, 3)
        cam = (base_to_cam[:3, :3] @ pts.T).T + base_to_cam[:3, 3]
        rvec, _ = cv2.Rodrigues(base_to_cam[:3, :3])
        px, _ = cv2.projectPoints(pts, rvec, base_to_cam[:3, 3], np.asarray(self.camera_matrix, dtype=float),
                                  np.asarray(self.distortion, dtype=float) if self.distortion else None)
        return [None if cam[i, 2] <= 1e-6 else (float(px[i, 0, 0]), float(px[i, 0, 1])) for i in range(len(pts))]

    # -- OpenCV FileStorage ---------------------------------------------------------
    @classmethod
    def load(cls, path: Union[str, Path]) -> "CameraModel":
        """Read an OpenCV (or ROS) calibration YAML."""
        import cv2

        p = Path(path).expanduser()
        if not p.is_file():
            raise ValueError(f"no calibration file {p}")
        try:
            fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
        except cv2.error as exc:
            raise ValueError(f"{p}: not an OpenCV calibration file: {exc}") from None
        try:
            if not fs.isOpened():
                raise ValueError(f"{p}: cannot be read as OpenCV YAML/XML/JSON")
            data: dict[str, Any] = {}
            for key, name in (("width", "image_width"), ("height", "image_height")):
                node = fs.getNode(name)
                if node.empty():
                    raise ValueError(f"{p}: missing {name}")
                data[key] = int(node.real())
            data["camera_matrix"] = _matrix(fs.getNode("camera_matrix"), p, "camera_matrix")
            dist = fs.getNode("distortion_coefficients")
            data["distortion"] = tuple(_matrix(dist, p, "distortion_coefficients", flat=True)) if not dist.empty() else ()
            ctb = fs.getNode("camera_to_base")
            if not ctb.empty():
                data["camera_to_base"] = _matrix(ctb, p, "camera_to_base")
        finally:
            fs.release()
        try:
            return cls.model_validate(data)
        except ValueError as exc:
            raise ValueError(f"{p}: {exc}") from None

    def save(self, path: Union[str, Path], **extra: Union[str, float, int]) -> Path:
        """Write an OpenCV calibration YAML; ``extra`` adds scalar entries
        (``avg_reprojection_error``, the board, the time)."""
        import cv2
        import numpy as np

        p = Path(path).expanduser()
        p.parent.mkdir(parents=True, exist_ok=True)
        fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
        try:
            fs.write("image_width", self.width)
            fs.write("image_height", self.height)
            fs.write("camera_matrix", np.asarray(self.camera_matrix, dtype=float))
            fs.write("distortion_coefficients", np.asarray(self.distortion or (0.0,) * 5, dtype=float).reshape(1, -1))
            if self.camera_to_base is not None:
                fs.write("camera_to_base", np.asarray(self.camera_to_base, dtype=float))
            for key, value in extra.items():
                fs.write(key, value)
        finally:
            fs.release()
        return p

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> "CameraModel":
        """Inline in a deployment file: ``width``, ``height``, ``camera_matrix``
        (3x3) or ``intrinsics = {fx, fy, cx, cy}``, ``distortion``, ``camera_to_base``."""
        d = dict(data)
        k = d.pop("intrinsics", None)
        if k is not None:
            if "camera_matrix" in d:
                raise ValueError("give camera_matrix or intrinsics, not both")
            try:
                d["camera_matrix"] = ((k["fx"], 0.0, k["cx"]), (0.0, k["fy"], k["cy"]), (0.0, 0.0, 1.0))
            except (KeyError, TypeError):
                raise ValueError("intrinsics needs fx, fy, cx and cy") from None
        return cls.model_validate(d)


def _matrix(node: Any, path: Path, name: str, *, flat: bool = False) -> Any:
    import numpy as np

    if node.empty():
        raise ValueError(f"{path}: missing {name}")
    if node.isMap() and not node.getNode("dt").empty():
        m = node.mat()
    elif node.isMap():  # ROS camera_calibration: rows, cols, data
        rows, cols, data = int(node.getNode("rows").real()), int(node.getNode("cols").real()), node.getNode("data")
        m = np.array([data.at(i).real() for i in range(data.size())], dtype=float).reshape(rows, cols)
    elif node.isSeq():
        m = np.array([node.at(i).real() for i in range(node.size())], dtype=float)
    else:
        raise ValueError(f"{path}: {name} is not a matrix")
    m = np.asarray(m, dtype=float)
    if flat:
        return [float(v) for v in m.reshape(-1)]
    if m.ndim == 1:
        n = int(round(len(m) ** 0.5))
        m = m.reshape(n, n)
    return tuple(tuple(float(v) for v in row) for row in m)
