"""Finger position counts <-> width in metres.

A 2F-85 does not span 0-255: its fingers stop a few counts short at each end
and the end counts differ between units, so the width is interpolated between
the counts measured fully open and fully closed (what the reference clients'
``auto_calibrate`` measures), not over 0-255."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Calibration"]


@dataclass(frozen=True)
class Calibration:
    open_count: int = 0
    closed_count: int = 255
    max_width: float = 0.085  # m between the fingers at open_count

    def __post_init__(self) -> None:
        if not 0 <= self.open_count < self.closed_count <= 255:
            raise ValueError(f"calibration needs 0 <= open count < closed count <= 255, got "
                             f"{self.open_count} and {self.closed_count}")

    def count(self, width: float) -> int:
        """The position request for ``width`` m (clamped to the measured span)."""
        frac = min(1.0, max(0.0, width / self.max_width))
        return round(self.closed_count - frac * (self.closed_count - self.open_count))

    def width(self, count: int) -> float:
        """The width at finger position ``count``, clamped to [0, max_width]."""
        frac = (self.closed_count - count) / (self.closed_count - self.open_count)
        return min(1.0, max(0.0, frac)) * self.max_width
