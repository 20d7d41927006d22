"""Colours as people say them and as devices report them.

A command colour is a name or ``#rrggbb``; devices report it as ``{"r","g","b"}``
(Home Assistant JSON), ``{"x","y"}`` or ``{"hue","saturation"}`` (Zigbee2MQTT),
``"r,g,b"`` (Home Assistant default schema) or hex (Tasmota, scaled by its
dimmer). They are compared as CIE xy chromaticity, which ignores brightness.
"""

from __future__ import annotations

import colorsys
import math
import re
from typing import Any, Optional

__all__ = ["NAMES", "parse_colour", "same_colour", "to_xy"]

NAMES: dict[str, tuple[int, int, int]] = {
    "red": (255, 0, 0), "green": (0, 255, 0), "blue": (0, 0, 255), "white": (255, 255, 255),
    "warm white": (255, 180, 107), "yellow": (255, 255, 0), "orange": (255, 128, 0), "purple": (128, 0, 255),
    "pink": (255, 105, 180), "cyan": (0, 255, 255), "magenta": (255, 0, 255), "turquoise": (64, 224, 208),
}
_HEX = re.compile(r"^#?([0-9a-fA-F]{6})([0-9a-fA-F]*)$")
XY_TOLERANCE = 0.04  # bulbs clip to their own gamut


def parse_colour(text: str) -> tuple[int, int, int]:
    """``"red"``, ``"#ff8000"`` or ``"255,128,0"`` as an RGB triple; ValueError otherwise."""
    key = " ".join(text.lower().split())
    if key in NAMES:
        return NAMES[key]
    rgb = _rgb(text)
    if rgb is None:
        raise ValueError(f"unknown colour {text!r}: say a name ({', '.join(NAMES)}) or #rrggbb")
    return rgb


def _rgb(value: Any) -> Optional[tuple[int, int, int]]:
    if isinstance(value, (list, tuple)) and len(value) >= 3:
        return int(value[0]), int(value[1]), int(value[2])
    if isinstance(value, str):
        m = _HEX.match(value.strip())
        if m:
            h = m.group(1)
            return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)
        parts = value.split(",")
        if len(parts) == 3:
            try:
                return int(float(parts[0])), int(float(parts[1])), int(float(parts[2]))
            except ValueError:
                return None
    return None


def _linear(channel: float) -> float:
    c = channel / 255
    return ((c + 0.055) / 1.055) ** 2.4 if c > 0.04045 else c / 12.92


def to_xy(value: Any) -> Optional[tuple[float, float]]:
    """CIE xy of a reported or requested colour; None if it cannot be read."""
    rgb: Optional[tuple[int, int, int]] = None
    if isinstance(value, dict):
        if "x" in value and "y" in value:
            try:
                return float(value["x"]), float(value["y"])
            except (TypeError, ValueError):
                return None
        if {"r", "g", "b"} <= set(value):
            rgb = _rgb((value["r"], value["g"], value["b"]))
        elif ("hue" in value or "h" in value) and ("saturation" in value or "s" in value):
            h = float(value.get("hue", value.get("h", 0))) / 360
            s = float(value.get("saturation", value.get("s", 0))) / 100
            r, g, b = colorsys.hsv_to_rgb(h, s, 1.0)
            rgb = (round(r * 255), round(g * 255), round(b * 255))
    else:
        rgb = _rgb(value)
    if rgb is None:
        return None
    r, g, b = (_linear(c) for c in rgb)
    x = r * 0.4124 + g * 0.3576 + b * 0.1805
    y = r * 0.2126 + g * 0.7152 + b * 0.0722
    z = r * 0.0193 + g * 0.1192 + b * 0.9505
    total = x + y + z
    if total == 0:
        return None
    return x / total, y / total


def same_colour(a: Any, b: Any, tolerance: float = XY_TOLERANCE) -> bool:
    xa, xb = to_xy(a), to_xy(b)
    return xa is not None and xb is not None and math.dist(xa, xb) <= tolerance
