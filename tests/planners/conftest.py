"""Fixtures of the planner tests: the canned model server (a real HTTP server
process on loopback), the paper's skills (a fixture plugin), and a tiny home world that
executes calls so the intent planner's closed loop can be exercised."""

from __future__ import annotations

import json
import subprocess
import sys
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

import pytest

from omniact_sdk.actions import CallOutcome, PlannerStep, ResultCode, SkillCall, SkillResult, StepFeedback
from omniact_sdk.planners.base import PlanningContext
from omniact_sdk.testing.paper_world import paper_world

HERE = Path(__file__).parent


class CannedServer:
    def __init__(self, url: str) -> None:
        self.url = url

    def script(self, *replies: dict[str, Any], default: Optional[dict[str, Any]] = None) -> None:
        body = json.dumps({"replies": list(replies), "default": default}).encode()
        req = urllib.request.Request(self.url + "/_script", data=body, method="POST",
                                     headers={"Content-Type": "application/json"})
        urllib.request.urlopen(req, timeout=5).read()

    def requests(self) -> list[dict[str, Any]]:
        return json.loads(urllib.request.urlopen(self.url + "/_requests", timeout=5).read())


@pytest.fixture(scope="session")
def canned_server() -> Any:
    proc = subprocess.Popen([sys.executable, str(HERE / "canned_server.py")], stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline() if proc.stdout else ""
        if not line.startswith("PORT "):
            raise RuntimeError(f"canned server did not start: {line!r}")
        yield CannedServer(f"http://127.0.0.1:{int(line.split()[1])}")
    finally:
        proc.terminate()
        proc.wait(timeout=5)


@pytest.fixture
def server(canned_server: CannedServer) -> CannedServer:
    canned_server.script()  # empty script, cleared request log
    return canned_server


@pytest.fixture(scope="session")
def paper_registry() -> Any:
    """The skills of the fixture plugin (the paper's action table), loaded through a plugin host."""
    from omniact_sdk.plugins import PluginHost

    from .paper_skills import PaperSkills

    host = PluginHost(autoload=False, builtins=False, environ={})
    host.register(PaperSkills(), name="test.paper_skills")
    return host.skills()


@pytest.fixture
def registry(paper_registry: Any) -> Any:
    return paper_registry


@pytest.fixture
def world() -> dict[str, list[str]]:
    return paper_world()


@dataclass
class HomeWorld:
    """What the executor would find: where objects are, what tools return.
    ``failures`` maps a skill name to result codes returned (in order) before it works."""

    location: str = "home"
    where: dict[str, str] = field(default_factory=lambda: {
        "umbrella": "entrance", "remote control": "sofa", "pillbox": "tray", "bowl": "table"})
    in_room: dict[str, str] = field(default_factory=lambda: {"sofa": "living room", "tray": "manipulation station",
                                                              "table": "manipulation station",
                                                              "basket": "manipulation station"})
    failures: dict[str, list[ResultCode]] = field(default_factory=dict)
    log: list[SkillCall] = field(default_factory=list)
    spoken: list[str] = field(default_factory=list)

    def room_of(self, place: str) -> str:
        return self.in_room.get(place, place)

    def execute(self, call: SkillCall) -> CallOutcome:
        self.log.append(call)
        p = call.parameters
        queued = self.failures.get(call.action)
        if queued:
            code = queued.pop(0)
            return CallOutcome(call=call, result=SkillResult.failure(code, f"{call.action} {code.value.lower()}"),
                               state_update="no visible change")
        if call.action == "navigate_to":
            self.location = p["target_location"]
            return CallOutcome(call=call, result=SkillResult.success("arrived", location=self.location))
        if call.action == "get_observation":
            visible = sorted(o for o, place in self.where.items() if self.room_of(place) == self.location
                             or place == self.location)
            return CallOutcome(call=call, result=SkillResult.success("observed", visible_objects=visible))
        if call.action == "pick_and_place":
            item = p["item_name"]
            if self.where.get(item) != p["source"]:
                return CallOutcome(call=call, result=SkillResult.failure(
                    ResultCode.NOT_FOUND, f"no {item} at the {p['source']}"))
            self.where[item] = p["target"]
            return CallOutcome(call=call, result=SkillResult.success("placed"),
                               state_update=f"the {item} is now in the {p['target']}")
        if call.action == "query_weather_api":
            return CallOutcome(call=call, result=SkillResult.success(
                "", summary="light rain expected from 3 pm, 80% chance", precipitation_probability=80))
        if call.action == "get_checklist":
            return CallOutcome(call=call, result=SkillResult.success(
                "", steps=["scrape the plates", "stack the bowls", "put them in the basket"]))
        if call.action == "control_light":
            return CallOutcome(call=call, result=SkillResult.success(
                "", device=p.get("device", ""), state="on" if p["action"] != "off" else "off"))
        if call.action == "speak":
            self.spoken.append(p["message"])
        return CallOutcome(call=call, result=SkillResult.success("ok"))


@dataclass
class LoopTrace:
    steps: list[PlannerStep]
    calls: list[SkillCall]
    question: Optional[str]
    spoken: list[str]


def run_loop(planner: Any, request: str, registry: Any, home: HomeWorld, *,
             world: Optional[dict[str, list[str]]] = None, max_steps: int = 40,
             extra: Optional[dict[str, Any]] = None) -> LoopTrace:
    """The agent loop in miniature: plan, validate, execute, feed back."""
    ctx = PlanningContext(request=request, registry=registry, world=world or paper_world(), extra=extra or {})
    steps: list[PlannerStep] = []
    for number in range(1, max_steps + 1):
        ctx.step_number = number
        step = planner.next_step(ctx)
        steps.append(step)
        if step.needs_human_input:
            return LoopTrace(steps, list(home.log), step.user_question, home.spoken)
        if step.next_step is None:
            return LoopTrace(steps, list(home.log), None, home.spoken)
        validated = registry.validate_step(step.model_dump(mode="json"))
        outcomes = [home.execute(bound.call) for bound in validated.calls]
        ctx.history.append(StepFeedback(step_number=number, outcomes=outcomes))
    raise AssertionError("the planner did not finish")


@pytest.fixture
def loop() -> Callable[..., LoopTrace]:
    return run_loop


@pytest.fixture
def make_home() -> Callable[..., HomeWorld]:
    return HomeWorld
