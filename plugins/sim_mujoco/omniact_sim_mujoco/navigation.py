"""2-D navigation on the home's floor plan: an occupancy grid built from the
scene description (walls and furniture, inflated by the robot's radius), A*
on it, and line-of-sight shortcuts that turn the cell path into waypoints.
Pure Python plus numpy; no simulator needed."""

from __future__ import annotations

import heapq
import math
from typing import TYPE_CHECKING, Optional

if TYPE_CHECKING:
    import numpy as np

    from .scene import HomeScene


class OccupancyGrid:
    """``occupied[i, j]`` for the cell at x = x0 + (i + 0.5) res, y = y0 + (j + 0.5) res."""

    def __init__(self, scene: "HomeScene", resolution: float = 0.05, robot_radius: float = 0.24,
                 margin: float = 0.06) -> None:
        import numpy as np

        from .mjcf_home import WALL_T, wall_segments

        self.res = resolution
        ex0, ey0, ex1, ey1 = scene.extent
        self.x0, self.y0 = ex0 - 0.2, ey0 - 0.2
        self.nx = int(math.ceil((ex1 - ex0 + 0.4) / resolution))
        self.ny = int(math.ceil((ey1 - ey0 + 0.4) / resolution))
        self.static = np.zeros((self.nx, self.ny), dtype=bool)  # what the map knows, not inflated
        for x0, y0, x1, y1, _ in wall_segments(scene):
            self._fill_box(min(x0, x1) - WALL_T / 2, min(y0, y1) - WALL_T / 2,
                           max(x0, x1) + WALL_T / 2, max(y0, y1) + WALL_T / 2)
        for f in scene.furniture:
            hx, hy, _ = f.half
            self._fill_box(f.x - hx, f.y - hy, f.x + hx, f.y + hy)
        self.inflate_by = robot_radius + margin
        self.extra = np.zeros_like(self.static)  # obstacles seen while driving
        self._rebuild()

    def _fill_box(self, x0: float, y0: float, x1: float, y1: float, layer: Optional["np.ndarray"] = None) -> None:
        grid = self.static if layer is None else layer
        i0, j0 = self.cell(x0, y0)
        i1, j1 = self.cell(x1, y1)
        grid[max(i0, 0):min(i1 + 1, self.nx), max(j0, 0):min(j1 + 1, self.ny)] = True

    def _rebuild(self) -> None:
        import numpy as np

        raw = self.static | self.extra
        r = int(math.ceil(self.inflate_by / self.res))
        inflated = raw.copy()
        ii, jj = np.nonzero(raw)
        # Disc dilation, done by offsets (grids here are small: ~170 x 130 cells).
        for di in range(-r, r + 1):
            for dj in range(-r, r + 1):
                if di * di + dj * dj > r * r:
                    continue
                a = np.clip(ii + di, 0, self.nx - 1)
                b = np.clip(jj + dj, 0, self.ny - 1)
                inflated[a, b] = True
        self.blocked = inflated

    def add_obstacle(self, x: float, y: float, radius: float) -> None:
        self._fill_box(x - radius, y - radius, x + radius, y + radius, layer=self.extra)
        self._rebuild()

    def clear_obstacles(self) -> None:
        self.extra[:] = False
        self._rebuild()

    def cell(self, x: float, y: float) -> tuple[int, int]:
        return int(math.floor((x - self.x0) / self.res)), int(math.floor((y - self.y0) / self.res))

    def center(self, i: int, j: int) -> tuple[float, float]:
        return self.x0 + (i + 0.5) * self.res, self.y0 + (j + 0.5) * self.res

    def known_occupied(self, x: float, y: float) -> bool:
        """Whether the map (not inflated, with a one-cell tolerance) has something at (x, y)."""
        i, j = self.cell(x, y)
        i0, i1, j0, j1 = max(i - 1, 0), min(i + 2, self.nx), max(j - 1, 0), min(j + 2, self.ny)
        return bool(self.static[i0:i1, j0:j1].any())

    def free(self, i: int, j: int) -> bool:
        return 0 <= i < self.nx and 0 <= j < self.ny and not self.blocked[i, j]

    def _nearest_free(self, i: int, j: int, reach: int = 8) -> Optional[tuple[int, int]]:
        if self.free(i, j):
            return i, j
        best = None
        for r in range(1, reach + 1):
            for di in range(-r, r + 1):
                for dj in range(-r, r + 1):
                    if max(abs(di), abs(dj)) == r and self.free(i + di, j + dj):
                        d = di * di + dj * dj
                        if best is None or d < best[0]:
                            best = (d, (i + di, j + dj))
            if best is not None:
                return best[1]
        return None

    def plan(self, start: tuple[float, float], goal: tuple[float, float]) -> Optional[list[tuple[float, float]]]:
        """Waypoints from ``start`` to ``goal`` (both included), or None if no path."""
        s = self._nearest_free(*self.cell(*start))
        g = self._nearest_free(*self.cell(*goal))
        if s is None or g is None:
            return None
        came: dict[tuple[int, int], tuple[int, int]] = {}
        cost = {s: 0.0}
        heap = [(0.0, s)]
        steps = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
                 (1, 1, 1.4142), (1, -1, 1.4142), (-1, 1, 1.4142), (-1, -1, 1.4142)]
        while heap:
            _, cur = heapq.heappop(heap)
            if cur == g:
                break
            c0 = cost[cur]
            for di, dj, w in steps:
                nxt = (cur[0] + di, cur[1] + dj)
                if not self.free(*nxt):
                    continue
                nc = c0 + w
                if nc < cost.get(nxt, math.inf):
                    cost[nxt] = nc
                    came[nxt] = cur
                    heapq.heappush(heap, (nc + math.hypot(nxt[0] - g[0], nxt[1] - g[1]), nxt))
        if g not in cost:
            return None
        cells = [g]
        while cells[-1] != s:
            cells.append(came[cells[-1]])
        cells.reverse()
        return [start] + [self.center(*c) for c in self._shortcut(cells)[1:-1]] + [goal]

    def _line_free(self, a: tuple[int, int], b: tuple[int, int]) -> bool:
        n = max(abs(b[0] - a[0]), abs(b[1] - a[1]))
        for k in range(n + 1):
            t = k / n if n else 0.0
            if not self.free(round(a[0] + t * (b[0] - a[0])), round(a[1] + t * (b[1] - a[1]))):
                return False
        return True

    def _shortcut(self, cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
        out = [cells[0]]
        i = 0
        while i < len(cells) - 1:
            j = len(cells) - 1
            while j > i + 1 and not self._line_free(cells[i], cells[j]):
                j -= 1
            out.append(cells[j])
            i = j
        return out


def path_length(points: list[tuple[float, float]]) -> float:
    return sum(math.dist(a, b) for a, b in zip(points, points[1:]))
