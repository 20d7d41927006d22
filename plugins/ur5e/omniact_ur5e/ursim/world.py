"""Objects on the table for the kinematic mode: the fingers stop on an object
between the pads, and a held object follows the TCP until released."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import motion as mo


@dataclass
class Item:
    name: str
    position: np.ndarray  # base frame, metres (centre)
    width: float = 0.04  # what the fingers close on
    held: bool = False


class KinematicWorld:
    capture = 0.02  # m: the TCP must be this close (xy) to the item's centre
    capture_z = 0.03

    def __init__(self) -> None:
        self.items: list[Item] = []

    def add(self, name: str, x: float, y: float, z: float, width: float = 0.04) -> None:
        self.items.append(Item(name, np.array([x, y, z], dtype=float), width))

    def between_fingers(self, tcp: np.ndarray) -> Optional[Item]:
        for it in self.items:
            d = tcp[:3, 3] - it.position
            if it.held or (np.hypot(d[0], d[1]) <= self.capture and abs(d[2]) <= self.capture_z):
                return it
        return None

    def update(self, tcp: np.ndarray, holding: bool, opening: bool) -> None:
        for it in self.items:
            if it.held and (not holding or opening):
                it.held = False
                it.position = np.array([it.position[0], it.position[1], max(it.position[2], 0.0)])
            if it.held:
                it.position = tcp[:3, 3].copy()
        if holding:
            it = self.between_fingers(tcp)
            if it is not None:
                it.held = True

    def snapshot(self) -> list[dict]:
        return [{"name": it.name, "position": it.position.round(4).tolist(), "held": it.held} for it in self.items]


def tcp_of(ctrl) -> np.ndarray:  # type: ignore[no-untyped-def]
    return mo.tcp_matrix(ctrl.q, ctrl.tcp)
