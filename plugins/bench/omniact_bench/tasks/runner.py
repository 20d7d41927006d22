"""Run suite tasks end to end on a simulator and score them.

One run = a fresh simulated world built from the run's scene (seed, initial
conditions), its perturbations armed, a fresh simulated household in the run's
initial device states (with its device faults), a session of the chosen
configuration, the agent handling the request, then the oracle, the device
states and the recorded calls scored by :func:`evaluate`.

Configurations (the paper's comparison; all share planner and skills):

``full``        monitor + reflective memory + step-wise replanning
``no_monitor``  step-wise planning without visual preemption or post-checks (SayCan-like)
``open_loop``   plan once, execute blind (Code-as-Policies-like)

The MQTT broker (embedded, in-process) is started once per runner and shared.
"""

from __future__ import annotations

import json
import logging
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional

from .evaluate import TaskScore, evaluate
from .records import load_run
from .schema import Suite, Task
from .setup import find_simulator, prepare_run, snapshot_devices

if TYPE_CHECKING:
    from omniact_sdk.agent import AgentEvent, RunResult
    from omniact_sdk.simulation import Simulator

log = logging.getLogger("omniact.tasks.runner")

CONFIGS = ("full", "no_monitor", "open_loop")

__all__ = ["CONFIGS", "RunRecord", "TaskRunner"]


@dataclass
class RunRecord:
    task_id: str
    platform: str
    level: str
    run: int
    perturbed: bool
    config: str
    score: TaskScore
    outcome: str
    run_dir: Optional[str]
    wall_s: float
    final_report: Optional[str]

    def as_dict(self) -> dict[str, Any]:
        return {"task_id": self.task_id, "platform": self.platform, "level": self.level, "run": self.run,
                "perturbed": self.perturbed, "config": self.config, "e2e": self.score.e2e,
                "sub": self.score.sub, "outcome": self.outcome, "run_dir": self.run_dir,
                "wall_s": round(self.wall_s, 3), "final_report": self.final_report}


#: Which world of the embedded deployment a platform's devices live in.
WORLD_OF = {"manipulation": "desk", "navigation": "home"}


def _embedded() -> dict[str, Any]:
    from omniact_sdk.config import load_deployment

    from ..plugin import EMBEDDED

    return load_deployment(EMBEDDED).model_dump()


class TaskRunner:
    """Runs tasks of a suite; use as a context manager (it owns the broker)."""

    def __init__(self, suite: Suite, *, config: str = "full", runs_root: Optional[Path] = None,
                 on_event: Optional[Callable[["AgentEvent"], None]] = None,
                 monitor: Optional[dict[str, Any]] = None, max_steps: int = 30,
                 speech_out: Optional[Callable[[str], Any]] = None,
                 memory: Optional[dict[str, Any]] = None, simulator: Optional["Simulator"] = None,
                 settings: Optional[dict[str, dict[str, Any]]] = None) -> None:
        if config not in CONFIGS:
            raise ValueError(f"unknown configuration {config!r}; choose one of {', '.join(CONFIGS)}")
        self.suite = suite
        self.config = config
        self.runs_root = Path(runs_root) if runs_root is not None else None
        self.on_event = on_event
        self.monitor_section = monitor
        self.max_steps = max_steps
        self.speech_out = speech_out  # where `speak` goes (e.g. WAV files); None: logged
        # The [memory] section; the default, a fresh in-memory store per run, keeps runs independent.
        self.memory = memory or {"backend": "memory"}
        # Extra [settings.*] sections merged over the embedded deployment's, e.g. an executor:
        # {"skills": {"pick_and_place": "lerobot"}, "lerobot": {"checkpoint": "..."}}.
        self.settings = settings or {}
        self._broker: Any = None
        self.simulator = simulator or find_simulator()  # the one a plugin registers (omniact_register_simulators)

    def __enter__(self) -> "TaskRunner":
        from omniact_iot_mqtt.embedded import EmbeddedBroker

        self._broker = EmbeddedBroker(port=0).start()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._broker is not None:
            self._broker.stop()
            self._broker = None

    # -- one run ----------------------------------------------------------------
    def deployment(self, task: Task, world_key: str, prefix: str) -> Any:
        """The embedded deployment, cut to the task's platform: its devices move to the
        run's own world, MQTT goes to the runner's broker under the run's topics."""
        from omniact_sdk.config import parse_deployment

        data = _embedded()
        data["name"] = f"suite-{self.suite.name}"
        data["devices"] = {name: {**d, "config": {**d["config"], "world": world_key}}
                           for name, d in data["devices"].items() if d["config"].get("world") == WORLD_OF[task.platform]}
        mqtt = {k: v for k, v in data["settings"].get("mqtt", {}).items()
                if k not in ("simulate_devices", "embedded_port")}  # the runner brings its own household and broker
        if task.platform != "manipulation":
            mqtt.pop("default_light", None)  # the desk's reading light is the default at the UR5e desk only
        data["settings"]["mqtt"] = {**mqtt, "url": self._broker.url, "discovery_prefix": f"{prefix}_ha",
                                    "zigbee2mqtt_base_topic": f"{prefix}_z2m"}
        if self.config == "open_loop":
            data["planner"] = {"name": "open_loop"}
        data["memory"] = dict(self.memory)
        for section, values in self.settings.items():
            data["settings"][section] = {**(data["settings"].get(section) or {}), **values}
        if self.monitor_section is not None:
            data["monitor"] = self.monitor_section
        return parse_deployment(data, source=f"suite {self.suite.name} task {task.id}")

    def run(self, task: Task, index: int, *, request: Optional[str] = None) -> RunRecord:
        """Run ``index`` of ``task``; ``request`` replaces the task's text (e.g. what
        speech recognition heard), scoring stays the task's."""
        from omniact_iot_mqtt.simulators import SimulatedHome

        from omniact_sdk.session import Session

        if self._broker is None:
            raise RuntimeError("use TaskRunner as a context manager")
        t0 = time.monotonic()
        setup = prepare_run(task, index)
        tag = uuid.uuid4().hex[:8]
        world = setup.open_world(self.simulator, key=f"task-{task.id}-{index}-{tag}")
        session: Optional[Session] = None
        home: Any = None
        try:
            home = SimulatedHome(self._broker.url, devices=setup.devices(), discovery_prefix=f"r{tag}_ha",
                                 zigbee2mqtt_base_topic=f"r{tag}_z2m").start()
            setup.inject_faults(home)
            session = Session(self.deployment(task, world.key, f"r{tag}"), monitor=self.config == "full",
                              runs_root=self.runs_root, on_event=self.on_event, max_steps=self.max_steps)
            session.start()
            if self.speech_out is not None:
                session.runtime.resources["speech_out"] = self.speech_out
            if self.suite.world is not None:  # the suite's aliases, on top of what the scene itself is called
                session.runtime.add_world_names({k: v for k, v in self.suite.world.model_dump().items() if v})
            result = session.handle(request or task.request, task_id=task.id,
                                    config={"suite": self.suite.name, "run": index, "configuration": self.config,
                                            "perturbed": setup.perturbed, "seed": setup.seed})
            score = self._score(task, result, world, home)
        finally:
            if session is not None:
                session.close()
            if home is not None:
                home.stop()
            world.close()
        return RunRecord(task_id=task.id, platform=task.platform, level=task.level, run=index,
                         perturbed=setup.perturbed, config=self.config, score=score, outcome=result.outcome,
                         run_dir=result.run_dir, wall_s=time.monotonic() - t0, final_report=result.final_report)

    def _score(self, task: Task, result: "RunResult", world: Any, home: Any) -> TaskScore:
        run = load_run(result.run_dir) if result.run_dir else {"outcome": result.outcome,
                                                               "final_report": result.final_report}
        score = evaluate(task, run, world.oracle(), snapshot_devices(home))
        if result.run_dir:
            path = Path(result.run_dir) / "run.json"
            meta = json.loads(path.read_text())
            meta["score"] = score.model_dump(mode="json")
            path.write_text(json.dumps(meta, indent=2) + "\n")
        return score
