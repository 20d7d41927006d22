"""Any MCP tool server as cyber skills, with no code:

    [settings.mcp.servers.calc]
    command = ["python", "-m", "my_calc_server"]   # stdio: a child process
    # url = "http://127.0.0.1:9000/mcp"            # or streamable HTTP
    prefix = "calc_"                               # skill names: calc_add, ...
    tools = ["add"]                                # optional: only these
    timeout_s = 30

At deployment start each server is connected, its tools listed, and each tool
registered as a cyber skill whose parameters model is built from the tool's
input schema (so planners see a strict schema and bad calls are refused before
they reach the server). Connections stay open until the deployment closes.
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import logging
import re
import threading
from typing import TYPE_CHECKING, Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, create_model, model_validator

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.config import section
from omniact_sdk.errors import ConfigError
from omniact_sdk.skills import Skill, SkillContext, SkillParams

if TYPE_CHECKING:
    from omniact_sdk.runtime import Runtime

__all__ = ["McpBridge", "McpServerSettings", "McpSettings", "attach", "params_model"]

log = logging.getLogger("omniact.mcp.client")
RESOURCE_KEY = "mcp.bridge"


class McpServerSettings(BaseModel):
    model_config = ConfigDict(extra="forbid")

    command: Optional[list[str]] = Field(default=None, min_length=1, description="stdio: the server's command line")
    url: Optional[str] = Field(default=None, pattern=r"^https?://", description="streamable HTTP endpoint")
    env: dict[str, str] = Field(default_factory=dict, description="extra environment of a stdio server")
    prefix: Optional[str] = Field(default=None, description="skill name prefix (default: NAME_)")
    tools: Optional[list[str]] = Field(default=None, description="only these tools (default: all)")
    timeout_s: float = Field(default=30.0, gt=0, le=600, description="connect and per-call time limit")

    @model_validator(mode="after")
    def _one_transport(self) -> "McpServerSettings":
        if (self.command is None) == (self.url is None):
            raise ValueError("give exactly one of command (stdio) or url (streamable HTTP)")
        return self


class McpSettings(BaseModel):
    model_config = ConfigDict(extra="forbid")

    servers: dict[str, McpServerSettings] = Field(default_factory=dict)


# -- JSON schema -> pydantic model ------------------------------------------------------
_SIMPLE: dict[str, Any] = {"string": str, "integer": int, "number": float, "boolean": bool}


def _field_type(prop: dict[str, Any]) -> Any:
    if "enum" in prop and prop["enum"] and all(isinstance(v, (str, int, bool)) for v in prop["enum"]):
        return Literal[tuple(prop["enum"])]  # type: ignore[misc]
    kind = prop.get("type")
    if isinstance(kind, list):  # ["string", "null"]: the non-null one, optional
        kinds = [k for k in kind if k != "null"]
        kind = kinds[0] if len(kinds) == 1 else None
    if kind in _SIMPLE:
        return _SIMPLE[kind]
    if kind == "array":
        inner = prop.get("items") or {}
        return list[_field_type(inner) if isinstance(inner, dict) and inner else Any]  # type: ignore[misc]
    if kind == "object":
        return dict[str, Any]
    return Any  # anyOf / oneOf / untyped: the server validates it


def params_model(tool_name: str, schema: Optional[dict[str, Any]]) -> type[BaseModel]:
    """A closed parameters model for an MCP tool's input schema (top-level
    properties typed; nested structure is checked by the server)."""
    schema = schema or {}
    if schema.get("type", "object") != "object":
        raise ValueError(f"tool {tool_name!r}: input schema is not an object schema")
    required = set(schema.get("required") or [])
    fields: dict[str, Any] = {}
    for name, prop in (schema.get("properties") or {}).items():
        if not name.isidentifier() or name.startswith("_"):
            raise ValueError(f"tool {tool_name!r}: parameter name {name!r} is not usable as a skill parameter")
        prop = prop if isinstance(prop, dict) else {}
        typ = _field_type(prop)
        info = {"description": prop.get("description")} if prop.get("description") else {}
        if name in required:
            fields[name] = (typ, Field(..., **info))
        else:
            fields[name] = (Optional[typ], Field(prop.get("default"), **info))
    model_name = "".join(p.capitalize() for p in re.split(r"[^A-Za-z0-9]+", tool_name) if p) + "Params"
    return create_model(model_name or "ToolParams", __base__=SkillParams, **fields)


class McpToolSkill(Skill):
    """One MCP tool as a cyber skill."""

    action_type = ActionType.TOOL
    domain = Domain.CYBER

    def __init__(self, bridge: "McpBridge", server: str, tool: Any, name: str) -> None:
        self.name = name  # type: ignore[misc]
        self.Params = params_model(tool.name, dict(tool.input_schema or {}))  # type: ignore[misc]
        self.description = (tool.description or f"the {tool.name} tool of the MCP server {server}").strip()  # type: ignore[misc]
        self.source_label = f"the {server} tool server"  # type: ignore[misc]
        self.tool = tool.name
        self.server = server
        self.bridge = bridge

    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        ctx.check_may_act()
        arguments = params.model_dump(exclude_none=True)
        try:
            result = self.bridge.call(self.server, self.tool, arguments, cancel=ctx.cancel)
        except TimeoutError as exc:
            return SkillResult.failure(ResultCode.TIMEOUT, str(exc))
        except ConnectionError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        text = "\n".join(getattr(c, "text", "") for c in result.content if getattr(c, "type", "") == "text").strip()
        data: dict[str, Any] = {"server": self.server, "tool": self.tool}
        if result.structured_content is not None:
            data["structured"] = result.structured_content
        if result.is_error:
            return SkillResult.failure(ResultCode.FAILED, text or f"{self.tool} reported an error", **data)
        return SkillResult.success(text or f"{self.tool}: done", **data)


class McpBridge:
    """The open MCP client sessions of one deployment, on an event loop of their own."""

    def __init__(self) -> None:
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="omniact-mcp", daemon=True)
        self._thread.start()
        self._clients: dict[str, Any] = {}
        self._stops: dict[str, asyncio.Event] = {}
        self._holders: dict[str, cf.Future[None]] = {}
        self.timeouts: dict[str, float] = {}

    def connect(self, name: str, server: McpServerSettings) -> list[Any]:
        """Open a session to ``server`` and return its tools."""
        from mcp import Client, StdioServerParameters

        target: Union[str, Any] = server.url if server.url else StdioServerParameters(
            command=server.command[0], args=server.command[1:], env={**_child_env(), **server.env} or None)
        ready: cf.Future[Any] = cf.Future()

        async def hold() -> None:
            stop = asyncio.Event()
            self._stops[name] = stop
            try:
                async with Client(target, read_timeout_seconds=server.timeout_s) as client:
                    self._clients[name] = client
                    ready.set_result((await client.list_tools()).tools)
                    await stop.wait()
            except BaseException as exc:  # connecting failed: tell the caller
                if not ready.done():
                    ready.set_exception(exc)
                else:
                    log.warning("MCP server %s: session ended: %s", name, exc)
            finally:
                self._clients.pop(name, None)

        self._holders[name] = asyncio.run_coroutine_threadsafe(hold(), self._loop)
        self.timeouts[name] = server.timeout_s
        try:
            return list(ready.result(timeout=server.timeout_s))
        except cf.TimeoutError:
            raise ConfigError(f"settings.mcp.servers.{name}: no answer within {server.timeout_s:g} s") from None
        except Exception as exc:
            raise ConfigError(f"settings.mcp.servers.{name}: cannot connect: {type(exc).__name__}: {exc}") from exc

    def call(self, name: str, tool: str, arguments: dict[str, Any], *, cancel: Any = None) -> Any:
        client = self._clients.get(name)
        if client is None:
            raise ConnectionError(f"the MCP server {name} is not connected")
        future = asyncio.run_coroutine_threadsafe(client.call_tool(tool, arguments), self._loop)
        timeout = self.timeouts.get(name, 30.0)
        waited = 0.0
        while True:
            try:
                return future.result(timeout=0.1)
            except cf.TimeoutError:
                waited += 0.1
                if cancel is not None and cancel.cancelled:
                    future.cancel()
                    from omniact_sdk.errors import SkillCancelled

                    raise SkillCancelled(cancel.reason)
                if waited >= timeout:
                    future.cancel()
                    raise TimeoutError(f"{tool} on the MCP server {name} did not answer within {timeout:g} s")
            except Exception as exc:
                raise ConnectionError(f"{tool} on the MCP server {name}: {type(exc).__name__}: {exc}") from exc

    def close(self) -> None:
        for name, stop in list(self._stops.items()):
            self._loop.call_soon_threadsafe(stop.set)
        for holder in self._holders.values():
            try:
                holder.result(timeout=5)
            except Exception:
                pass
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)


def _child_env() -> dict[str, str]:
    import os

    return dict(os.environ)


def _skill_name(prefix: str, tool: str) -> str:
    name = re.sub(r"[^A-Za-z0-9_]", "_", f"{prefix}{tool}")
    return name if name[:1].isalpha() else f"mcp_{name}"


def attach(runtime: "Runtime") -> McpBridge:
    """Connect every configured server and register its tools as skills of ``runtime``."""
    settings = section(runtime.settings, "mcp", McpSettings)
    bridge = McpBridge()
    runtime.resources[RESOURCE_KEY] = bridge  # closed with the other resources
    for name, server in settings.servers.items():
        tools = bridge.connect(name, server)
        wanted = set(server.tools) if server.tools is not None else None
        missing = sorted((wanted or set()) - {t.name for t in tools})
        if missing:
            raise ConfigError(f"settings.mcp.servers.{name}.tools: the server has no tool {', '.join(missing)}")
        prefix = server.prefix if server.prefix is not None else f"{name}_"
        for tool in tools:
            if wanted is not None and tool.name not in wanted:
                continue
            try:
                skill = McpToolSkill(bridge, name, tool, _skill_name(prefix, tool.name))
            except ValueError as exc:
                log.warning("MCP server %s: tool skipped: %s", name, exc)
                continue
            runtime.registry.register(skill, owner=f"mcp:{name}")
            log.info("MCP server %s: tool %s is skill %s", name, tool.name, skill.name)
    return bridge
