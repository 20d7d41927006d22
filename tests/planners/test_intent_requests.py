"""The paper's six example requests and their rephrasings resolve to the right
calls (data file), and what cannot be resolved comes back as a question."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from omniact_sdk.planners.dry_run import dry_run
from omniact_sdk.planners.intent import IntentPlanner

DATA = json.loads((Path(__file__).parent / "data" / "requests.json").read_text(encoding="utf-8"))
CASES = DATA["cases"]


def test_data_covers_the_paper_table() -> None:
    paper = [c for c in CASES if c["kind"] == "paper"]
    assert len(paper) == 6 and len({c["task"] for c in paper}) == 6
    assert sum(c["kind"] == "rephrasing" for c in CASES) >= 30


def _planned(request: str, registry: Any, world: Any) -> tuple[list[dict[str, Any]], bool, Any]:
    result = dry_run(IntentPlanner(), request, registry, world=world)
    calls = result.as_json()
    report = bool(calls) and calls[-1]["action"] == "speak"
    return (calls[:-1] if report else calls), report, result


@pytest.mark.parametrize("case", CASES, ids=[f"{c['task']}:{c['request'][:40]}" for c in CASES])
def test_request_resolves_to_expected_calls(case: dict[str, Any], registry: Any, world: Any) -> None:
    calls, report, result = _planned(case["request"], registry, world)
    assert result.question is None, result.question
    assert calls == case["calls"]
    assert report is case["report"]


@pytest.mark.parametrize("case", DATA["unmatched"], ids=[c["request"][:40] for c in DATA["unmatched"]])
def test_unresolvable_clause_is_a_question(case: dict[str, Any], registry: Any, world: Any) -> None:
    result = dry_run(IntentPlanner(), case["request"], registry, world=world)
    assert result.calls == []  # nothing runs before the user answers
    assert result.question is not None
    for word in case["question_contains"]:
        assert word.lower() in result.question.lower(), result.question
