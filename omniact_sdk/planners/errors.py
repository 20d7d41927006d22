"""Planner errors."""

from __future__ import annotations

from ..errors import OmniActError


class PlannerError(OmniActError):
    """The planner cannot produce a valid step (the message says why and what to try)."""
