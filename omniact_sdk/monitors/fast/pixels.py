"""Pixel measures of the fast tier: the object's view in one fixed camera, and
what changed between two frames inside its regions. NumPy and OpenCV are
imported where used."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

if TYPE_CHECKING:
    import numpy as np

    from ...hal.camera import Frame
    from ..appearance import ColourModel, Prepared

__all__ = ["Box", "View", "arrival", "arrived_fraction", "brightness_gain", "centroid", "changed", "dilate", "dist",
           "frame_time", "grow", "hue_pixels", "is_shown", "new_pixels"]

Box = tuple[int, int, int, int]


def frame_time(f: "Frame") -> float:
    return f.sim_time if f.sim_time is not None else f.timestamp


@dataclass
class View:
    """One fixed camera's view of the object at the start of a call."""

    camera: str
    model: "ColourModel"
    source: Box
    target: Optional[Box]
    spot: Box  # the object's learned bounding box, grown a little
    before: "Prepared"


def grow(box: Box, px: int, shape: tuple[int, int]) -> Box:
    h, w = shape
    return (max(0, box[0] - px), max(0, box[1] - px), min(w, box[2] + px), min(h, box[3] + px))


def new_pixels(view: View, prep: "Prepared", level: int) -> "np.ndarray":
    """Object-like pixels that changed since the *before* frame (0/1, whole frame)."""
    return view.model.match(prep) & changed(view.before, prep, level)


def arrival(view: View, new: "np.ndarray", box: Optional[Box] = None) -> Optional["np.ndarray"]:
    """The new object-like pixels in the target region (or ``box``; 0/1, in its
    coordinates), leaving out where it overlaps the source region."""
    if view.target is None:
        return None
    x0, y0, x1, y1 = box or view.target
    out = new[y0:y1, x0:x1].copy()
    sx0, sy0, sx1, sy1 = view.source
    ox0, oy0, ox1, oy1 = max(x0, sx0), max(y0, sy0), min(x1, sx1), min(y1, sy1)
    if ox0 < ox1 and oy0 < oy1:  # from this camera the two places overlap: that part proves nothing
        out[oy0 - y0:oy1 - y0, ox0 - x0:ox1 - x0] = 0
    return out


def arrived_fraction(view: View, prep: "Prepared", level: int) -> float:
    """New object-like pixels in the target region, as a fraction of the object's learned area."""
    new = arrival(view, new_pixels(view, prep, level))
    return 0.0 if new is None else float(new.sum()) / max(view.model.area, 1)


def is_shown(view: View, new: "np.ndarray") -> bool:
    """The object is in this fixed view somewhere off its old spot: new
    object-like pixels worth a fifth of its area."""
    x0, y0, x1, y1 = view.spot
    return int(new.sum()) - int(new[y0:y1, x0:x1].sum()) >= 0.2 * view.model.area


def dilate(mask: "np.ndarray", px: int = 2) -> "np.ndarray":
    import cv2

    return cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_RECT, (2 * px + 1, 2 * px + 1))).astype(bool)


def dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return float(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5)


def centroid(mask: "np.ndarray") -> Optional[tuple[float, float]]:
    import numpy as np

    ys, xs = np.nonzero(mask)
    return (float(xs.mean()), float(ys.mean())) if len(xs) else None


def hue_pixels(image: "np.ndarray", hue: int, sat: int) -> int:
    """Pixels of the object's nominal colour in a quarter-size copy of the whole
    image: averaging 4x4 blocks removes most sensor noise and shading speckle,
    so the count follows the object's apparent size, not its texture."""
    import cv2

    from ..appearance import hue_mask

    h, w = image.shape[:2]
    small = cv2.resize(image, (max(1, w // 4), max(1, h // 4)), interpolation=cv2.INTER_AREA)
    return int(hue_mask(cv2.cvtColor(small, cv2.COLOR_RGB2HSV), hue, sat).sum())


def changed(a: "Prepared", b: "Prepared", level: int) -> "np.ndarray":
    """Where two frames differ, after matching their overall brightness."""
    import numpy as np

    import cv2

    gain = brightness_gain(a, b)
    scaled = np.clip(b.gray.astype(np.float32) * gain, 0, 255).astype(np.uint8) if abs(gain - 1) > 0.02 else b.gray
    diff = cv2.absdiff(a.gray, scaled)
    return (diff >= level).astype(np.uint8)


def brightness_gain(a: "Prepared", b: "Prepared") -> float:
    import numpy as np

    mb = float(np.median(b.gray))
    return float(np.median(a.gray)) / mb if mb > 1 else 1.0
