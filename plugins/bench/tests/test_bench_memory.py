"""The memory benchmark runs through ``omniact bench`` and honours --cases."""

from __future__ import annotations

import json

from omniact_bench.benchmarks.memory import build_trace, DEFAULTS
from omniact_bench.benchmarks.memory_cases import default_cases
from omniact_sdk.cli import main as cli
from omniact_sdk.memory import EstimatingTokenCounter

KEYS = {"max_tokens", "final_tokens", "recall", "compression", "update_ms_median", "retrieve_ms_median"}


def test_quick_run_through_the_cli_writes_results(tmp_path, capsys):
    assert cli(["bench", "memory", "--quick", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "memory_quick.json").read_text())
    assert set(report["strategies"]) == {"raw", "sliding_window", "turn_summary", "episodic", "full"}
    for s in report["strategies"].values():
        assert KEYS <= set(s)
    full, raw = report["strategies"]["full"], report["strategies"]["raw"]
    assert full["max_tokens"] <= 4000 < raw["max_tokens"]  # the budget holds where the raw history does not
    assert full["recall"] == 1.0, "the full memory must still recall every seeded constraint"
    assert report["strategies"]["sliding_window"]["recall"] < full["recall"]
    assert full["compression"] < 0.5
    lines = (tmp_path / "memory_tokens_quick.csv").read_text().splitlines()
    assert lines[0] == "case,scenario,round,kind,raw,sliding_window,turn_summary,episodic,full"
    assert "full" in capsys.readouterr().out


def test_traces_are_seeded_by_the_case_id_and_reach_the_target_size():
    counter = EstimatingTokenCounter()
    case = default_cases()["cases"][0]
    settings = {**DEFAULTS, "accumulated_tokens": 20_000, "min_rounds": 60}
    a, b = build_trace(case, settings, counter), build_trace(case, settings, counter)
    assert [r.request for r in a.rounds] == [r.request for r in b.rounds]
    other = build_trace({**case, "id": "another"}, settings, counter)
    assert [r.request for r in other.rounds] != [r.request for r in a.rounds]
    assert len(a.rounds) >= 60 and a.accumulated_tokens >= 20_000
    assert a.rounds[-1].kind == "downstream"
    stamps = [e.timestamp for r in a.rounds for e in r.events]
    assert stamps == sorted(stamps)


def test_custom_case_file(tmp_path):
    cases = {"format": "omniact-memory-cases/1", "defaults": {"accumulated_tokens": 3000, "min_rounds": 12},
             "cases": [{"id": "mine-1", "scenario": "custom",
                        "seed_episodes": [{"id": "s1", "position": 0.0, "events": [
                            {"kind": "preference", "content": "the cat must stay indoors",
                             "category": "hard_preference"}]}],
                        "constraints": [{"id": "c1", "episode": "s1", "evidence": ["cat must stay indoors"]}],
                        "downstream": {"request": "Open the garden door.", "needs": ["c1"]}}]}
    path = tmp_path / "cases.json"
    path.write_text(json.dumps(cases))
    assert cli(["bench", "memory", "--cases", str(path), "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "memory.json").read_text())
    assert report["cases"] == 1
    assert report["strategies"]["full"]["recall"] == 1.0


def test_bench_command_lists_benchmarks(capsys):
    assert cli(["bench"]) == 2
    assert "memory" in capsys.readouterr().out


def test_acting_quick_run_scores_what_the_agent_executes(tmp_path):
    """One dev case of each kind through the real agent loop: memory must change
    what is executed, and a ban must be refused by the guard, not merely asked about."""
    assert cli(["bench", "memory", "--acting", "dev", "--quick", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "memory_acting_dev_quick.json").read_text())
    s = report["strategies"]
    assert set(s) == {"none", "raw", "sliding_window", "turn_summary", "episodic", "full"}
    assert report["cases"] == 7  # default, explicit_wins, forbid, forbid_inactive, revoked, replaced, unrelated
    assert s["full"]["satisfaction"] > s["none"]["satisfaction"]
    assert s["full"]["satisfaction"] > s["sliding_window"]["satisfaction"]
    outcomes = {(o["case"], o["strategy"]): o for o in report["outcomes"]}
    forbid = next(o["case"] for o in report["outcomes"] if o["kind"] == "forbid")
    assert outcomes[(forbid, "none")]["violated"], "without memory the banned call runs"
    assert outcomes[(forbid, "full")]["satisfied"] and outcomes[(forbid, "full")]["refused"]


def test_acting_case_files_are_checked(tmp_path):
    import pytest

    from omniact_bench.benchmarks.memory_acting import load_cases

    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "omniact-memory-acting/1", "cases": [
        {"id": "x", "kind": "default", "said": [{"position": 0.2, "text": "hi"}], "clock": "25:00",
         "request": "r", "expect": {"calls": [{"action": "speak"}]}}]}))
    with pytest.raises(SystemExit, match="clock must be HH:MM"):
        load_cases(bad)
    from omniact_bench.benchmarks.memory import CASES_DIR
    from omniact_bench.benchmarks.memory_acting import SPLITS

    for split, files in SPLITS.items():
        ids = [c["id"] for name in files for c in load_cases(CASES_DIR / name)["cases"]]
        assert len(ids) >= 40 and len(set(ids)) == len(ids), split
