"""Closed-loop execution (paper §3.3): the executor, its frame pump, the
asynchronous preemption watcher, the emergency stop and failure reflections."""

from .estop import EmergencyStop
from .executor import Executor, ExecutorSettings
from .pump import FramePump
from .reflection import FailureReflection, reflect

__all__ = ["EmergencyStop", "Executor", "ExecutorSettings", "FailureReflection", "FramePump", "reflect"]
