"""A deployment ready to take requests: runtime, memory, planner, monitor,
executor and agent wired together the way the deployment file says.

    with Session(load_deployment("embedded")) as session:
        result = session.handle("Go to the entrance and check whether the umbrella is there.")
        print(result.final_report, result.run_dir)

``omniact run``, ``omniact demo`` and ``omniact bench tasks`` all go through here.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional

from .agent import Agent, AgentEvent, RunResult
from .config import NO_MONITOR, Deployment, section
from .runtime import Runtime
from .trace import RunTrace, new_run_dir

if TYPE_CHECKING:
    from .engine import Executor

log = logging.getLogger("omniact.session")

__all__ = ["Session"]


class Session:
    """Options override the deployment file for one session:

    ``planner``: a planner object or a registered planner name; ``monitor``:
    ``False`` runs physical calls without visual supervision (the no-monitor
    baseline), as does ``[monitor] name = "none"`` in the deployment file; ``memory``: keyword overrides for :meth:`Runtime.make_memory`
    (e.g. ``backend="memory"``); ``runs_root``: where run folders go.
    """

    def __init__(self, deployment: Deployment, *, planner: Any = None, monitor: bool = True,
                 memory: Optional[dict[str, Any]] = None, runs_root: Optional[Path] = None,
                 on_event: Optional[Callable[[AgentEvent], None]] = None, max_steps: int = 30,
                 runtime: Optional[Runtime] = None) -> None:
        self.deployment = deployment
        self._planner_arg = planner
        self._monitor_on = monitor and deployment.monitor.name != NO_MONITOR
        self._memory_overrides = dict(memory or {})
        self.runs_root = Path(runs_root) if runs_root is not None else None
        self.on_event = on_event
        self.max_steps = max_steps
        self.runtime = runtime or Runtime(deployment)
        self.memory: Any = None
        self.planner: Any = None
        self.executor: Optional["Executor"] = None
        self.agent: Optional[Agent] = None

    def start(self) -> "Session":
        from .engine import Executor, ExecutorSettings

        rt = self.runtime.start()
        try:
            self.memory = rt.make_memory(**self._memory_overrides)
            self.memory.add_skill_priors(rt.registry)
            planner = self._planner_arg
            self.planner = rt.make_planner(planner) if planner is None or isinstance(planner, str) else planner
            monitor = rt.make_monitor() if self._monitor_on else None
            config = section(rt.settings, "executor", ExecutorSettings)
            if not self._monitor_on:
                config = config.model_copy(update={"watch": False, "verify": False})
            self.executor = Executor(rt.devices, settings=rt.settings, resources=rt.resources, monitor=monitor,
                                     sensory=self.memory.sensory, reflections=self.memory, config=config)
            rt.on_close(self.executor.close)
            self.agent = Agent(rt, self.planner, self.executor, memory=self.memory, max_steps=self.max_steps,
                               on_event=self.on_event)
        except BaseException:
            rt.close()
            raise
        return self

    @property
    def monitored(self) -> bool:
        """Whether physical calls are watched and verified by a monitor."""
        return self._monitor_on

    def handle(self, request: str, *, task_id: Optional[str] = None,
               config: Optional[dict[str, Any]] = None, run_dir: Optional[Path] = None,
               on_step: Optional[Callable[[dict[str, Any]], None]] = None) -> RunResult:
        """Run one request to the end, traced to a fresh run folder (``run_dir``
        if given, which a caller such as ``omniact serve`` names up front);
        ``on_step`` gets each step record as it is written to ``steps.jsonl``."""
        if self.agent is None or self.executor is None:
            raise RuntimeError("call start() (or use the session as a context manager) first")
        run_dir = run_dir if run_dir is not None else new_run_dir(request, root=self.runs_root)
        self.executor.config = self.executor.config.model_copy(update={"frames_dir": str(run_dir / "frames")})
        trace = RunTrace(run_dir, request, task_id=task_id, on_step=on_step, config={
            "deployment": self.deployment.name, "planner": getattr(self.planner, "name", type(self.planner).__name__),
            "monitor": self._monitor_on, **(config or {}),
        })
        return self.agent.handle(request, trace=trace)

    def close(self) -> None:
        self.runtime.close()

    def __enter__(self) -> "Session":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
