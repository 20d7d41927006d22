"""The shipped suite's shape, and the loader's errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from omniact_bench.tasks import SuiteError, load_suite
from omniact_bench.tasks.schema import CallMade, DeviceState, SpokenFact, SpokenPresence

PAPER = {
    "Pick up the pillbox from the tray and put it into the basket.",
    "Set the water heater's target temperature to 55°C.",
    "Check the simple steps for organizing the dishes, turn on the light to 80% brightness, put the bowls into the "
    "basket, and report the result.",
    "Go to the entrance area and check whether the umbrella is still there.",
    "Turn up the brightness of the living-room light, then go to the living room and check whether the remote "
    "control is on the sofa.",
    "Check whether it is going to rain today, turn on the entrance light, go to the entrance area and check whether "
    "the umbrella is still there, then report the result to me.",
}


@pytest.fixture(scope="module")
def suite():  # type: ignore[no-untyped-def]
    return load_suite()


def test_forty_tasks_split_as_in_the_paper(suite) -> None:  # type: ignore[no-untyped-def]
    assert len(suite.tasks) == 40
    assert suite.counts() == {p: {"L1": 4, "L2": 8, "L3": 8} for p in ("manipulation", "navigation")}


def test_the_paper_examples_are_there_verbatim(suite) -> None:  # type: ignore[no-untyped-def]
    assert PAPER <= {t.request for t in suite.tasks}
    assert {t.request for t in suite.tasks if t.origin == "paper"} == PAPER


def test_three_runs_and_at_least_one_perturbed(suite) -> None:  # type: ignore[no-untyped-def]
    for t in suite.tasks:
        assert len(t.runs) == 3, t.id
        assert not t.runs[0].perturbed, f"{t.id}: run 0 is the clean run"
        assert any(r.perturbed for r in t.runs), t.id
        assert len({r.seed for r in t.runs}) == 3, f"{t.id}: seeds must vary"


def test_levels_use_the_modalities_they_claim(suite) -> None:  # type: ignore[no-untyped-def]
    physical = {"pick_and_place", "navigate_to", "get_observation"}
    for t in suite.tasks:
        cyber = [p for p in t.predicates if isinstance(p, DeviceState)
                 or (isinstance(p, CallMade) and p.skill not in physical)]
        spoken = [p for p in t.predicates if isinstance(p, (SpokenPresence, SpokenFact))]
        if t.level == "L1":
            assert not cyber and not spoken, t.id
        elif t.level == "L2":
            assert cyber and not spoken, t.id
        else:
            assert cyber and spoken and t.speech_input, t.id
            tools = [p for p in t.predicates if isinstance(p, CallMade) and p.skill not in physical]
            assert tools and any(isinstance(p, DeviceState) for p in t.predicates), f"{t.id}: web/API and IoT"


def test_no_repeated_templates(suite) -> None:  # type: ignore[no-untyped-def]
    """No two requests share their wording once objects, places and devices are taken out."""
    names = {"pillbox", "bowls", "bottle", "water bottle", "sponge", "cup", "book", "remote control", "remote",
             "umbrella", "tray", "basket", "table", "entrance", "entrance area", "kitchen", "sofa", "living room",
             "corner area", "manipulation station"}
    pattern = re.compile(r"\b(" + "|".join(sorted(map(re.escape, names), key=len, reverse=True)) + r")\b")
    shapes = [pattern.sub("X", t.request.lower()) for t in suite.tasks]
    assert len(set(shapes)) == len(shapes)


def test_diverse_objects_devices_and_tools(suite) -> None:  # type: ignore[no-untyped-def]
    devices = {p.device for t in suite.tasks for p in t.predicates if isinstance(p, DeviceState)}
    tools = {p.skill for t in suite.tasks for p in t.predicates if isinstance(p, CallMade)} - {
        "navigate_to", "get_observation"}
    moved = {p.object for t in suite.tasks if t.platform == "manipulation" for s in t.subtasks for p in s.check
             if p.type == "object_at"}
    assert len(devices) == 7 and len(tools) >= 10 and len(moved) >= 7


def _write(tmp_path: Path, data: object, name: str = "s.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return p


TINY = {"name": "tiny", "tasks": [{"id": "go", "platform": "navigation", "level": "L1", "request": "go to the kitchen",
                                   "subtasks": [{"name": "there", "check": [{"type": "base_at", "place": "kitchen"}]}],
                                   "runs": [{"seed": 0}]}]}


def test_a_suite_file_loads_as_json_or_toml(tmp_path: Path) -> None:
    assert load_suite(_write(tmp_path, TINY)).task("go").request == "go to the kitchen"
    toml = """name = "tiny"
[[tasks]]
id = "go"
platform = "navigation"
level = "L1"
request = "go to the kitchen"
runs = [{seed = 0}, {seed = 1, inject = [{kind = "lighting_change", magnitude = 0.5}]}]
[[tasks.subtasks]]
name = "there"
check = [{type = "base_at", place = "kitchen"}]
"""
    s = load_suite(_write(tmp_path, toml, "s.toml"))
    assert s.tasks[0].runs[1].perturbed and s.tasks[0].runs[1].inject[0].kind == "lighting_change"


def test_errors_name_the_file_task_and_field(tmp_path: Path) -> None:
    bad = json.loads(json.dumps(TINY))
    bad["tasks"][0]["subtasks"][0]["check"][0] = {"type": "base_at", "plcae": "kitchen"}
    with pytest.raises(SuiteError) as e:
        load_suite(_write(tmp_path, bad))
    msg = str(e.value)
    assert "s.json" in msg and "tasks[go].subtasks[there].check[0]" in msg and "plcae" in msg
    bad["tasks"][0]["subtasks"][0]["check"][0] = {"type": "teleport"}
    with pytest.raises(SuiteError, match="teleport"):
        load_suite(_write(tmp_path, bad))
    dup = {**TINY, "tasks": TINY["tasks"] * 2}
    with pytest.raises(SuiteError, match="duplicate task id 'go'"):
        load_suite(_write(tmp_path, dup))
    with pytest.raises(SuiteError, match="not valid JSON"):
        load_suite(_write(tmp_path, "{nope"))
    with pytest.raises(SuiteError, match="not found"):
        load_suite(tmp_path / "missing.json")
    with pytest.raises(KeyError, match="no task 'x'"):
        load_suite(_write(tmp_path, TINY)).task("x")


def test_docs_cover_every_key_and_predicate() -> None:
    """docs/tasks.md documents every field of the format, so it cannot drift."""
    from typing import get_args

    from omniact_bench.tasks import schema

    doc = (Path(__file__).resolve().parents[4] / "docs" / "tasks.md").read_text(encoding="utf-8")
    for model in (schema.Task, schema.InitialConditions, schema.RunSpec, schema.DeviceFault, schema.SimPerturbation):
        for key in model.model_fields:
            assert f"`{key}`" in doc, f"docs/tasks.md does not mention {model.__name__}.{key}"
    predicates = get_args(get_args(schema.Predicate)[0])
    for p in predicates:
        kind = get_args(p.model_fields["type"].annotation)[0]
        assert f"| `{kind}` |" in doc, f"docs/tasks.md has no row for predicate {kind}"
        for key in set(p.model_fields) - {"type"}:
            assert f"`{key}`" in doc, f"docs/tasks.md does not mention {kind}.{key}"
