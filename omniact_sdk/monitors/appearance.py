"""Per-object appearance models for the pixel tier (OpenCV).

An object is found in the *before* frame inside its source region by its
nominal hue (from the calibration), then its actual colour under the current
light and camera is learned as a hue-saturation histogram from those pixels.
Later frames are back-projected through that histogram, so lighting changes
(which mostly scale brightness) and camera noise matter little.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

if TYPE_CHECKING:
    import numpy as np

__all__ = ["ColourModel", "Prepared", "prepare"]

H_BINS, S_BINS = 30, 16
HUE_TOL = 5  # OpenCV hue units (0-180) around the nominal hue
SAT_TOL = 50  # saturation stays put under lighting changes; it tells wood from an orange box
MIN_SAT, MIN_VAL = 70, 35  # below these a pixel's hue is noise
BACKPROJECT_ON = 40  # of 255: a pixel "looks like" the object


def _cv():  # type: ignore[no-untyped-def]
    try:
        import cv2
    except ImportError:
        raise ImportError("the fast monitor needs OpenCV: pip install 'omniact-sdk[cv]'") from None
    return cv2


@dataclass
class Prepared:
    """One frame, smoothed and converted once per check."""

    rgb: "np.ndarray"
    hsv: "np.ndarray"
    gray: "np.ndarray"  # small, blurred, for differencing

    @property
    def shape(self) -> tuple[int, int]:
        return self.rgb.shape[0], self.rgb.shape[1]


def prepare(image: "np.ndarray") -> Prepared:
    cv2 = _cv()
    smooth = cv2.GaussianBlur(image, (3, 3), 0)
    hsv = cv2.cvtColor(smooth, cv2.COLOR_RGB2HSV)
    gray = cv2.GaussianBlur(cv2.cvtColor(smooth, cv2.COLOR_RGB2GRAY), (5, 5), 0)
    return Prepared(rgb=image, hsv=hsv, gray=gray)


def nominal_hsv(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    import numpy as np

    cv2 = _cv()
    px = np.array([[rgb]], dtype=np.uint8)
    h, s, v = cv2.cvtColor(px, cv2.COLOR_RGB2HSV)[0, 0]
    return int(h), int(s), int(v)


def hue_mask(hsv: "np.ndarray", hue: int, sat: int, tol: int = HUE_TOL) -> "np.ndarray":
    """Pixels near a nominal hue (circular) and saturation, bright enough to trust."""
    import numpy as np

    h = hsv[..., 0].astype(np.int16)
    d = np.abs(h - hue)
    d = np.minimum(d, 180 - d)
    s = hsv[..., 1].astype(np.int16)
    return ((d <= tol) & (np.abs(s - sat) <= SAT_TOL) & (s >= MIN_SAT) & (hsv[..., 2] >= MIN_VAL)).astype(np.uint8)


class ColourModel:
    """A hue-saturation histogram of one object, learned from a mask."""

    def __init__(self, hist: "np.ndarray", area: int, centroid: tuple[float, float],
                 bbox: tuple[int, int, int, int]) -> None:
        self.hist = hist
        self.area = area  # pixels of the object where it was learned
        self.centroid = centroid
        self.bbox = bbox  # x0, y0, x1, y1 in the learning frame

    @classmethod
    def learn(cls, frame: Prepared, roi: tuple[int, int, int, int], rgb: tuple[int, int, int],
              min_area: int = 6) -> Optional["ColourModel"]:
        """Find the object by its nominal hue inside ``roi``; None if not visible there."""
        import numpy as np

        cv2 = _cv()
        x0, y0, x1, y1 = roi
        hue, sat, _ = nominal_hsv(rgb)
        if sat < MIN_SAT:
            return None  # achromatic classes cannot be told from their surroundings by colour
        sub = frame.hsv[y0:y1, x0:x1]
        mask = hue_mask(sub, hue, sat)
        n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
        if n <= 1:
            return None
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        area = int(stats[best, cv2.CC_STAT_AREA])
        if area < min_area:
            return None
        full = np.zeros(frame.hsv.shape[:2], dtype=np.uint8)
        full[y0:y1, x0:x1][labels == best] = 255
        hist = cv2.calcHist([frame.hsv], [0, 1], full, [H_BINS, S_BINS], [0, 180, 0, 256])
        cv2.normalize(hist, hist, 0, 255, cv2.NORM_MINMAX)
        bx, by, bw, bh = (int(v) for v in stats[best, :4])
        cx, cy = cents[best]
        return cls(hist, area, (float(cx) + x0, float(cy) + y0), (bx + x0, by + y0, bx + x0 + bw, by + y0 + bh))

    def match(self, frame: Prepared, roi: Optional[tuple[int, int, int, int]] = None) -> "np.ndarray":
        """A 0/1 mask of pixels that look like the object (inside ``roi`` if given)."""
        import numpy as np

        cv2 = _cv()
        hsv = frame.hsv if roi is None else frame.hsv[roi[1]:roi[3], roi[0]:roi[2]]
        bp = cv2.calcBackProject([hsv], [0, 1], self.hist, [0, 180, 0, 256], 1)
        ok = (bp >= BACKPROJECT_ON) & (hsv[..., 1] >= MIN_SAT) & (hsv[..., 2] >= MIN_VAL)
        return ok.astype(np.uint8)

    def count(self, frame: Prepared, roi: Optional[tuple[int, int, int, int]] = None) -> int:
        return int(self.match(frame, roi).sum())
