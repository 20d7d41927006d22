"""The task suite as data: schema, loader, run set-up and the evaluator.

- :func:`load_suite` reads a suite file (the shipped 40-task suite by default);
- :func:`prepare_run` turns a task's run into scene, perturbations and device states;
- :func:`evaluate` scores a run from recorded data into a :class:`TaskScore`.

Importing this package imports neither the simulator nor MQTT.
"""

from __future__ import annotations

from .evaluate import TaskScore, evaluate
from .loader import SuiteError, load_suite, parse_suite
from .records import CallRecord, load_run
from .schema import Suite, Task
from .setup import RunSetup, prepare_run, snapshot_devices

__all__ = ["CallRecord", "RunSetup", "Suite", "SuiteError", "Task", "TaskScore", "evaluate", "load_run", "load_suite",
           "parse_suite", "prepare_run", "snapshot_devices"]
