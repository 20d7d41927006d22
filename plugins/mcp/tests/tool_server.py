"""A small MCP tool server written with the same SDK, for the client tests:
``python tool_server.py`` serves over stdio, ``python tool_server.py --http PORT``
over streamable HTTP on 127.0.0.1."""

from __future__ import annotations

import sys

import anyio
import mcp_types as types
from mcp.server.lowlevel import Server

TOOLS = [
    types.Tool(name="add", description="Add two whole numbers.",
               input_schema={"type": "object", "properties": {"a": {"type": "integer"}, "b": {"type": "integer"}},
                             "required": ["a", "b"]}),
    types.Tool(name="shout", description="Say a text in capitals, with an optional number of exclamation marks.",
               input_schema={"type": "object", "properties": {
                   "text": {"type": "string", "description": "what to shout"},
                   "marks": {"type": "integer", "default": 1},
                   "tone": {"type": "string", "enum": ["happy", "angry"]}}, "required": ["text"]}),
    types.Tool(name="fail", description="Always reports a tool error.",
               input_schema={"type": "object", "properties": {}}),
]


async def list_tools(ctx, params):  # type: ignore[no-untyped-def]
    return types.ListToolsResult(tools=TOOLS)


async def call_tool(ctx, params):  # type: ignore[no-untyped-def]
    args = params.arguments or {}
    if params.name == "add":
        total = args["a"] + args["b"]
        return types.CallToolResult(content=[types.TextContent(type="text", text=str(total))],
                                    structured_content={"sum": total})
    if params.name == "shout":
        text = args["text"].upper() + "!" * int(args.get("marks", 1))
        return types.CallToolResult(content=[types.TextContent(type="text", text=text)])
    return types.CallToolResult(content=[types.TextContent(type="text", text="this tool always fails")], is_error=True)


server = Server("test-tools", on_list_tools=list_tools, on_call_tool=call_tool)

if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--http":
        import uvicorn

        uvicorn.run(server.streamable_http_app(), host="127.0.0.1", port=int(sys.argv[2]), log_level="warning")
    else:
        from mcp.server.stdio import stdio_server

        async def main() -> None:
            async with stdio_server() as (read, write):
                await server.run(read, write, server.create_initialization_options())

        anyio.run(main)
