"""The everyday-phrasing suite (``suite_natural.json``) loads and keeps its shape.
Data only: no simulator, no broker."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

from omniact_bench.tasks import load_suite
from omniact_bench.tasks.schema import Suite

NATURAL = Path(str(resources.files("omniact_bench.tasks").joinpath("data", "suite_natural.json")))


@pytest.fixture(scope="module")
def suite() -> Suite:
    return load_suite(NATURAL)


def test_natural_suite_loads_with_its_own_name(suite: Suite) -> None:
    assert suite.name == "omniact-natural"
    assert suite.name != load_suite().name


def test_natural_suite_size_platforms_and_levels(suite: Suite) -> None:
    assert len(suite.tasks) >= 24
    counts = suite.counts()
    assert set(counts) == {"manipulation", "navigation"}
    for platform, levels in counts.items():
        assert set(levels) == {"L1", "L2", "L3"}, platform


def test_natural_suite_ids_are_unique_and_new(suite: Suite) -> None:
    ids = [t.id for t in suite.tasks]
    assert len(ids) == len(set(ids))
    assert not set(ids) & {t.id for t in load_suite().tasks}


def test_natural_suite_runs_follow_the_protocol(suite: Suite) -> None:
    for t in suite.tasks:
        assert len(t.runs) == 3, t.id
        assert not t.runs[0].perturbed, f"{t.id}: run 0 is the clean run"
        assert len({r.seed for r in t.runs}) == 3, f"{t.id}: seeds must vary"
