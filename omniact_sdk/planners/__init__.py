"""Planners: the contract here; implementations in submodules."""

from .base import Planner, PlanningContext

__all__ = ["Planner", "PlanningContext"]
