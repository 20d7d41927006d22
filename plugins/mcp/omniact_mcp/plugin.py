"""The MCP plugin's hooks: the ``omniact mcp`` command, and at deployment start
the tools of every configured MCP server registered as skills."""

from __future__ import annotations

from omniact_sdk import hookimpl


@hookimpl
def omniact_register_commands(register):  # type: ignore[no-untyped-def]
    register("mcp", "omniact_mcp.command")


@hookimpl
def omniact_runtime_started(runtime):  # type: ignore[no-untyped-def]
    if not (runtime.settings.get("mcp") or {}).get("servers"):
        return
    from .client import attach

    attach(runtime)
