"""The offline intent planner (``intent``): hassil sentence templates, closed loop."""

from .clauses import Atom, split_atoms
from .matcher import ClauseMatch, IntentMatcher, Unmatched, split_fixed
from .planner import IntentPlanner, Plan

__all__ = ["Atom", "ClauseMatch", "IntentMatcher", "IntentPlanner", "Plan", "Unmatched", "split_atoms",
           "split_fixed"]
