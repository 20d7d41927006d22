"""Fixtures for the core tests: real installed entry points via a temporary
``*.dist-info`` folder on ``sys.path`` (what pip writes), not pm.register."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Callable

import pytest

from omniact_sdk.testing.distributions import write_distribution

ROOT = Path(__file__).resolve().parents[2]


GOOD_PLUGIN = '''
from pydantic import Field
from omniact_sdk import hookimpl
from omniact_sdk.actions import ActionType, Domain, SkillResult
from omniact_sdk.skills import Skill, SkillParams

class EchoParams(SkillParams):
    text: str = Field(max_length=100)

class Echo(Skill):
    """Repeat the text back."""
    name = "echo"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = EchoParams
    def execute(self, params, ctx):
        return SkillResult.success(params.text, text=params.text)

@hookimpl
def omniact_register_skills(register):
    register(Echo())
'''

BROKEN_IMPORT = '''
raise RuntimeError("this plugin is broken on purpose")
'''

BROKEN_REGISTER = '''
from omniact_sdk import hookimpl
from omniact_sdk.actions import ActionType, Domain
from omniact_sdk.skills import Skill

class Half(Skill):
    name = "half_registered"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    def execute(self, params, ctx): ...

@hookimpl
def omniact_register_skills(register):
    register(Half())
    raise ValueError("registration blew up after one skill")
'''


@pytest.fixture
def plugin_site(tmp_path: Path) -> Path:
    """A folder with three installed test distributions: good, broken on import,
    broken during registration."""
    site = tmp_path / "site"
    write_distribution(site, "omniact-test-good", "1.2.3", {"omniact_test_good": GOOD_PLUGIN},
                       {"test.good": "omniact_test_good"})
    write_distribution(site, "omniact-test-broken", "0.0.1", {"omniact_test_broken": BROKEN_IMPORT},
                       {"test.broken": "omniact_test_broken"})
    write_distribution(site, "omniact-test-halfway", "0.0.2", {"omniact_test_halfway": BROKEN_REGISTER},
                       {"test.halfway": "omniact_test_halfway"})
    return site


@pytest.fixture
def on_path(monkeypatch: pytest.MonkeyPatch) -> Callable[[Path], None]:
    def add(site: Path) -> None:
        monkeypatch.syspath_prepend(str(site))
        for mod in [m for m in sys.modules if m.startswith("omniact_test_")]:
            monkeypatch.delitem(sys.modules, mod)

    return add


@pytest.fixture
def run_cli() -> Callable[..., subprocess.CompletedProcess]:
    """Run the real ``omniact`` command in a subprocess."""

    def run(*args: str, site: Path | None = None, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
        full_env = {k: v for k, v in os.environ.items() if not k.startswith("OMNIACT_")}
        if site is not None:
            full_env["PYTHONPATH"] = os.pathsep.join([str(site), full_env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        full_env.update(env or {})
        return subprocess.run([sys.executable, "-m", "omniact_sdk.cli", *args], capture_output=True, text=True,
                              env=full_env, timeout=120, cwd=ROOT)

    return run
