"""A deployment's action space as an MCP server (``omniact mcp serve``).

Every offered skill is an MCP tool whose input schema is the skill's strict
JSON schema. A tool call goes through the same gates as a planner's call
(:meth:`omniact_sdk.agent.Agent.call`): the user's standing rules in memory
(the constraint guard), strict validation, the executor (the visual monitor on
physical calls, the e-stop, time limits), and memory records the result. Calls
run one at a time (the same policy as ``omniact serve``). The answer is the
outcome as JSON: result code, message, state update and the monitor's verdict;
anything but OK is an MCP tool error (``isError``), so a model sees it.
"""

from __future__ import annotations

import asyncio
import json
import threading
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from omniact_sdk.session import Session

__all__ = ["build_server", "outcome_json"]


def outcome_json(feedback: Any) -> dict[str, Any]:
    if feedback.error:
        return {"ok": False, "code": "INVALID", "error": feedback.error}
    o = feedback.outcomes[0]
    return {"ok": o.ok, "code": o.result.code.value, "message": o.result.message,
            "state_update": o.state_update, "verdict": o.verdict,
            "data": {k: v for k, v in o.result.data.items() if k in ("verification", "rule", "structured")}}


def build_server(session: "Session") -> Any:
    import mcp_types as types
    from mcp.server.lowlevel import Server

    from omniact_sdk import __version__

    lock = threading.Lock()  # one call at a time: physical calls never overlap
    registry = session.runtime.registry

    async def list_tools(ctx: Any, params: Any) -> Any:
        return types.ListToolsResult(tools=[
            types.Tool(name=s.name, description=s.summary() or s.name, input_schema=s.parameters_schema())
            for s in registry])

    def run(name: str, arguments: dict[str, Any]) -> dict[str, Any]:
        assert session.agent is not None
        with lock:
            return outcome_json(session.agent.call(name, arguments))

    async def call_tool(ctx: Any, params: Any) -> Any:
        out = await asyncio.to_thread(run, params.name, dict(params.arguments or {}))
        return types.CallToolResult(content=[types.TextContent(type="text", text=json.dumps(out, default=str))],
                                    structured_content=out, is_error=not out["ok"])

    return Server("omniact", version=__version__,
                  instructions="The tools are an OmniAct deployment's skills. Every call is checked against the "
                               "user's rules, validated strictly, executed with the visual monitor watching "
                               "physical actions, and remembered.",
                  on_list_tools=list_tools, on_call_tool=call_tool)
