"""Plugins add CLI subcommands (``omniact_register_commands``) and named
deployments (``omniact_register_deployments``); the core names neither."""

from __future__ import annotations

from pathlib import Path

import pytest

from omniact_sdk.config import load_deployment
from omniact_sdk.errors import ConfigError

from .conftest import write_distribution

COMMANDS_PLUGIN = '''
from pathlib import Path
from omniact_sdk import hookimpl

class Hello:
    HELP = "say hello"
    def add_arguments(self, parser):
        parser.add_argument("--name", default="world")
    def run(self, args):
        print(f"hello {args.name}")
        return 0

@hookimpl
def omniact_register_commands(register):
    register("hello", Hello())
    register("run", Hello())            # the core's own name: ignored
    register("gone", "omniact_test_missing_module")   # cannot be imported: skipped

@hookimpl
def omniact_register_deployments(register):
    register("tiny", Path(__file__).with_name("tiny.toml"))
'''


@pytest.fixture
def commands_site(tmp_path: Path) -> Path:
    site = tmp_path / "site"
    write_distribution(site, "omniact-test-commands", "0.1", {"omniact_test_commands": COMMANDS_PLUGIN},
                       {"test.commands": "omniact_test_commands"})
    (site / "tiny.toml").write_text('name = "tiny"\n')
    return site


def test_a_plugin_adds_a_command_and_cannot_replace_a_core_one(commands_site, run_cli):
    proc = run_cli("hello", "--name", "arm", site=commands_site)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "hello arm"
    listed = run_cli("--help", site=commands_site)
    assert "hello" in listed.stdout and "gone" not in listed.stdout
    assert "run one request end to end" in run_cli("run", "--help", site=commands_site).stdout


def test_a_named_deployment_comes_from_a_plugin(commands_site, run_cli):
    proc = run_cli("plugins", "--json", "--config", "tiny", site=commands_site)
    assert proc.returncode == 0, proc.stderr


def test_without_the_bench_distribution_embedded_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("OMNIACT_DISABLE_PLUGIN_AUTOLOAD", "1")
    with pytest.raises(ConfigError, match="omniact-bench"):
        load_deployment("embedded")


def test_a_path_that_does_not_exist_is_still_a_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_deployment(str(tmp_path / "nope.toml"))
