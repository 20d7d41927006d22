"""`omniact bench tasks --executor`: which strategy runs pick_and_place in the suite runs."""

from __future__ import annotations

import pytest

from omniact_bench.benchmarks.tasks import executor_settings, main


def test_executor_settings():
    assert executor_settings("scripted") == {}
    assert executor_settings("lerobot:act_cup_tray_features") == {
        "skills": {"pick_and_place": "lerobot"}, "lerobot": {"checkpoint": "act_cup_tray_features"}}
    for bad in ("lerobot", "lerobot:", "policy:x"):
        with pytest.raises(ValueError, match="unknown executor"):
            executor_settings(bad)


def test_bad_executor_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--executor", "nonsense", "--tasks", "m-l1-cup-to-tray"])
    assert exc.value.code == 2 and "unknown executor 'nonsense'" in capsys.readouterr().err


def test_runner_deployment_carries_the_executor():
    from omniact_bench.tasks.loader import load_suite
    from omniact_bench.tasks.runner import TaskRunner

    suite = load_suite()
    task = suite.task("m-l1-cup-to-tray")
    with TaskRunner(suite, settings=executor_settings("lerobot:act_cup_tray_features")) as runner:
        dep = runner.deployment(task, "w1", "p1")
    settings = dep.model_dump()["settings"]
    assert settings["skills"]["pick_and_place"] == "lerobot"
    assert settings["lerobot"] == {"checkpoint": "act_cup_tray_features"}
    assert settings["mqtt"]["discovery_prefix"] == "p1_ha"  # the rest of the deployment is untouched
    with TaskRunner(suite) as runner:
        assert "lerobot" not in runner.deployment(task, "w1", "p1").model_dump()["settings"]
