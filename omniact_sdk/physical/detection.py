"""Detectors: what is in a camera frame, and where.

A detector is registered by name through ``omniact_register_detectors`` as a
factory ``factory(**options)``; the deployment picks one in
``[settings.skills] detector`` / ``detector_options``. The core ships
:class:`ColorDetector` (colour thresholds, NumPy only), enough for marked
objects and for tests; a learned detector is another plugin.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Optional, Sequence

if TYPE_CHECKING:
    from ..hal import Camera, Frame

__all__ = ["ColorDetector", "Detection", "Detector"]


@dataclass(frozen=True)
class Detection:
    """One object found in one frame."""

    label: str  # instance or class name, as planners say it ("cup", "pillbox")
    pixel: tuple[float, float]  # (u, v): centre in the image, pixels
    pixels: int = 0  # area in pixels
    score: float = 1.0
    #: metres in the camera frame (x right, y down, z forward), when the detector
    #: knows depth; None: only the pixel is known.
    position: Optional[tuple[float, float, float]] = None
    kind: str = ""  # class name when ``label`` is an instance name


class Detector(ABC):
    @abstractmethod
    def detect(self, frame: "Frame", camera: Optional["Camera"] = None) -> list[Detection]:
        """Every known object visible in ``frame`` (taken by ``camera``)."""

    def labels(self) -> Sequence[str]:
        """The labels it can find ([] when open-vocabulary or unknown)."""
        return ()


class ColorDetector(Detector):
    """Finds each label by its RGB colour: pixels within ``tolerance`` of it,
    at least ``min_pixels`` of them; the centre is their centroid."""

    def __init__(self, colors: Mapping[str, Sequence[int]], tolerance: int = 30, min_pixels: int = 10) -> None:
        for label, rgb in colors.items():
            if len(rgb) != 3 or not all(0 <= int(c) <= 255 for c in rgb):
                raise ValueError(f"detector colour of {label!r} must be [r, g, b] in 0..255, got {list(rgb)}")
        self.colors = {label: tuple(int(c) for c in rgb) for label, rgb in colors.items()}
        self.tolerance = int(tolerance)
        self.min_pixels = int(min_pixels)

    def labels(self) -> Sequence[str]:
        return tuple(self.colors)

    def detect(self, frame: "Frame", camera: Optional["Camera"] = None) -> list[Detection]:
        import numpy as np

        img = frame.image.astype(np.int16)
        out = []
        for label, rgb in self.colors.items():
            mask = np.all(np.abs(img - np.array(rgb, dtype=np.int16)) <= self.tolerance, axis=-1)
            n = int(mask.sum())
            if n < self.min_pixels:
                continue
            vs, us = np.nonzero(mask)
            out.append(Detection(label=label, pixel=(float(us.mean()), float(vs.mean())), pixels=n))
        return out
