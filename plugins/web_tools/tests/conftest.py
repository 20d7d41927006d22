"""Shared fixtures: the twelve tools through their real entry points, a threaded
loopback HTTP server (pytest-httpserver), and a call helper."""

from __future__ import annotations

from typing import Any, Callable, Iterator, Optional

import pytest
from pytest_httpserver import HTTPServer

from omniact_sdk.actions import SkillResult
from omniact_sdk.plugins import PluginHost
from omniact_sdk.skills import SkillContext, SkillRegistry

# A fixed clock so offline answers and date windows are reproducible.
FIXED_NOW = "2026-12-13T09:15:00+01:00"
BASE_SETTINGS: dict[str, Any] = {"fixed_now": FIXED_NOW, "timezone": "Europe/Berlin"}


@pytest.fixture(scope="session")
def registry() -> SkillRegistry:
    return PluginHost(only=["web_tools.*"], strict=True, builtins=False).skills()


@pytest.fixture(scope="session")
def _server() -> Iterator[HTTPServer]:
    # Threaded, so a handler that sleeps past the client's timeout does not block the next test.
    server = HTTPServer(host="127.0.0.1", port=0, threaded=True)
    server.start()
    yield server
    server.clear()
    if server.is_running():
        server.stop()


@pytest.fixture
def httpserver(_server: HTTPServer) -> Iterator[HTTPServer]:
    _server.clear()
    yield _server
    _server.clear()


Caller = Callable[..., SkillResult]


@pytest.fixture
def call(registry: SkillRegistry) -> Caller:
    """``call(tool, params, settings=None, ctx=None)``: validate and run one tool."""

    def run(tool: str, params: dict[str, Any], settings: Optional[dict[str, Any]] = None,
            ctx: Optional[SkillContext] = None) -> SkillResult:
        skill = registry.get(tool)
        table = {**BASE_SETTINGS, **(settings or {})}
        ctx = ctx or SkillContext()
        ctx.settings = {"web_tools": table}
        result = skill.execute(skill.Params.model_validate(params), ctx)
        assert isinstance(result, SkillResult)
        return result

    return run
