"""Helpers for world-name entries (``"canonical|alias"``); the names themselves
are a :class:`omniact_sdk.world.WorldNames` that plugins contribute."""

from __future__ import annotations


def names_of(entry: str) -> list[str]:
    """``"living room|lounge"`` -> ``["living room", "lounge"]``."""
    return [n.strip() for n in entry.split("|") if n.strip()]


def canonical(entry: str) -> str:
    names = names_of(entry)
    return names[0] if names else entry.strip()
