"""A small inline-SVG line chart (no plotting library needed)."""

from __future__ import annotations

import math
from html import escape
from typing import Sequence

__all__ = ["line_chart"]


def _nice_max(v: float) -> float:
    if v <= 0:
        return 1.0
    exp = 10 ** math.floor(math.log10(v))
    for m in (1, 2, 2.5, 5, 10):
        if v <= m * exp:
            return m * exp
    return 10 * exp


def line_chart(xs: Sequence[float], ys: Sequence[float], *, width: int = 1080, height: int = 240,
               x_label: str = "", y_label: str = "", title: str = "") -> str:
    """An SVG line chart with axes, ticks and a tooltip per point."""
    if not xs:
        return '<p class="muted">no steps recorded</p>'
    left, right, top, bottom = 64, 16, 16, 40
    w, h = width - left - right, height - top - bottom
    x0, x1 = min(xs), max(xs)
    y1 = _nice_max(max(ys))
    span = (x1 - x0) or 1.0

    def px(x: float) -> float:
        return left + (x - x0) / span * w if x1 > x0 else left + w / 2

    def py(y: float) -> float:
        return top + h - (y / y1) * h

    parts = [f'<svg class="chart" viewBox="0 0 {width} {height}" width="{width}" height="{height}" '
             f'role="img" aria-label="{escape(title or y_label)}">']
    for i in range(5):  # horizontal grid and y ticks
        v = y1 * i / 4
        y = py(v)
        parts.append(f'<line x1="{left}" y1="{y:.1f}" x2="{left + w}" y2="{y:.1f}" class="grid"/>')
        parts.append(f'<text x="{left - 6}" y="{y + 4:.1f}" text-anchor="end" class="tick">{v:g}</text>')
    ticks = sorted(set(xs)) if len(set(xs)) <= 12 else [x0 + span * i / 10 for i in range(11)]
    for x in ticks:
        parts.append(f'<text x="{px(x):.1f}" y="{top + h + 16}" text-anchor="middle" class="tick">{x:g}</text>')
    parts.append(f'<line x1="{left}" y1="{top + h}" x2="{left + w}" y2="{top + h}" class="axis"/>')
    parts.append(f'<line x1="{left}" y1="{top}" x2="{left}" y2="{top + h}" class="axis"/>')
    points = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in zip(xs, ys))
    parts.append(f'<polyline points="{points}" class="series"/>')
    for x, y in zip(xs, ys):
        parts.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3.5" class="point">'
                     f'<title>step {x:g}: {y:g} tokens</title></circle>')
    if x_label:
        parts.append(f'<text x="{left + w / 2}" y="{height - 6}" text-anchor="middle" class="label">'
                     f'{escape(x_label)}</text>')
    if y_label:
        parts.append(f'<text x="14" y="{top + h / 2}" text-anchor="middle" class="label" '
                     f'transform="rotate(-90 14 {top + h / 2})">{escape(y_label)}</text>')
    parts.append("</svg>")
    return "".join(parts)
