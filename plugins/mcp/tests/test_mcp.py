"""MCP both ways, on real transports: an MCP tool server written with the
same SDK becomes cyber skills (stdio and streamable HTTP), and ``omniact mcp
serve`` exposes a deployment's skills to an MCP client (stdio), every call
through the guard, strict validation and the executor."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("mcp")

from omniact_sdk.config import parse_deployment  # noqa: E402
from omniact_sdk.runtime import StartupError  # noqa: E402
from omniact_sdk.session import Session  # noqa: E402

SERVER = Path(__file__).with_name("tool_server.py")
BARE = '[monitor]\nname = "none"\n[memory]\nbackend = "memory"\n[settings.web_tools]\nprovider = "offline"\n'


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _session(server_table: str) -> Session:
    return Session(parse_deployment(BARE + server_table))


def _check_tools(session: Session) -> None:
    registry = session.runtime.registry
    assert registry.owner("calc_add") == "mcp:calc"
    add = registry.get("calc_add")
    schema = add.parameters_schema()
    assert schema["required"] == ["a", "b"] and schema["additionalProperties"] is False
    assert schema["properties"]["a"]["type"] == "integer"
    assert "Add two whole numbers" in add.summary()
    agent = session.agent
    assert agent is not None
    ok = agent.call("calc_add", {"a": 2, "b": 40}).outcomes[0]
    assert ok.ok and ok.result.message == "42" and ok.result.data["structured"] == {"sum": 42}
    shout = agent.call("calc_shout", {"text": "hi", "marks": 3}).outcomes[0]
    assert shout.result.message == "HI!!!"
    # Strict validation in front of the server: wrong types, unknown keys and bad enum values never reach it.
    for bad in ({"a": "2", "b": 40}, {"a": 1}, {"a": 1, "b": 2, "c": 3}):
        assert agent.call("calc_add", bad).error, bad
    assert agent.call("calc_shout", {"text": "x", "tone": "sad"}).error
    failed = agent.call("calc_fail", {}).outcomes[0]
    assert failed.result.code.value == "FAILED" and "always fails" in failed.result.message


def test_stdio_tool_server_becomes_skills() -> None:
    table = f'[settings.mcp.servers.calc]\ncommand = {json.dumps([sys.executable, str(SERVER)])}\n'
    with _session(table) as session:
        _check_tools(session)
        assert session.memory.stats()["events"] >= 4  # every call remembered, like a planner's
        # The guard stands in front of every external call as of a planner's: the user's rule refuses it.
        if session.runtime.registry.find("control_air_conditioner") is not None:
            session.memory.add_reflection("Never turn on the air conditioner")
            refused = session.agent.call("control_air_conditioner", {"action": "on"}).outcomes[0]
            assert refused.result.code.value == "REJECTED" and "Never turn on the air conditioner" in refused.result.message


def test_streamable_http_tool_server_becomes_skills() -> None:
    port = _free_port()
    proc = subprocess.Popen([sys.executable, str(SERVER), "--http", str(port)])
    try:
        deadline = time.monotonic() + 30
        while socket.socket().connect_ex(("127.0.0.1", port)) != 0:
            assert time.monotonic() < deadline and proc.poll() is None, "the test server did not start"
            time.sleep(0.1)
        table = f'[settings.mcp.servers.calc]\nurl = "http://127.0.0.1:{port}/mcp"\ntools = ["add", "shout", "fail"]\n'
        with _session(table) as session:
            _check_tools(session)
    finally:
        proc.terminate()
        proc.wait(10)


def test_bad_server_settings_name_the_key() -> None:
    with pytest.raises(StartupError, match="settings.mcp.servers.calc: .*exactly one of command"):
        _session('[settings.mcp.servers.calc]\nurl = "http://127.0.0.1:1/mcp"\ncommand = ["x"]\n').start()
    table = f'[settings.mcp.servers.calc]\ncommand = {json.dumps([sys.executable, str(SERVER)])}\ntools = ["nope"]\n'
    with pytest.raises(StartupError, match="settings.mcp.servers.calc.tools: the server has no tool nope"):
        _session(table).start()


def test_mcp_serve_exposes_the_action_space(tmp_path: Path) -> None:
    import anyio
    from mcp import Client, StdioServerParameters

    config = tmp_path / "bare.toml"
    config.write_text(BARE)
    params = StdioServerParameters(command=sys.executable, args=[
        "-m", "omniact_sdk.cli", "mcp", "serve", "--config", str(config), "--runs-dir", str(tmp_path / "runs")])

    async def go() -> dict:
        async with Client(params, read_timeout_seconds=120) as client:
            tools = {t.name: t for t in (await client.list_tools()).tools}
            ok = await client.call_tool("get_checklist", {"name": "simple steps for organizing the dishes"})
            bad = await client.call_tool("get_checklist", {"name": 5})
            unknown = await client.call_tool("no_such_skill", {})
            return {"tools": tools, "ok": ok, "bad": bad, "unknown": unknown}

    out = anyio.run(go)
    tools = out["tools"]
    assert {"speak", "get_checklist", "store_memory", "pick_and_place"} <= set(tools)
    schema = tools["get_checklist"].input_schema
    assert schema["additionalProperties"] is False and "name" in schema["properties"]
    assert out["ok"].is_error is False and out["ok"].structured_content["code"] == "OK"
    assert out["bad"].is_error is True and out["bad"].structured_content["code"] == "INVALID"
    assert out["unknown"].is_error is True and "no_such_skill" in out["unknown"].structured_content["error"]
