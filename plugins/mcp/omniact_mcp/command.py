"""``omniact mcp serve``: a deployment's action space as MCP tools (stdio, or
streamable HTTP on loopback)."""

from __future__ import annotations

import argparse
import logging
import sys

HELP = "MCP: 'omniact mcp serve' exposes the deployment's skills as MCP tools (guard, validation, executor in front)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="mcp_command", metavar="ACTION", required=True)
    p = sub.add_parser("serve", help="serve the action space over MCP (stdio by default)")
    p.add_argument("--config", metavar="FILE", default="embedded", help="deployment file (default: embedded)")
    p.add_argument("--transport", choices=["stdio", "http"], default="stdio")
    p.add_argument("--host", default="127.0.0.1", help="with --transport http: loopback only")
    p.add_argument("--port", type=int, default=8421, help="with --transport http (0: any free one)")
    p.add_argument("--runs-dir", metavar="DIR", help="where frames of physical calls go")
    p.add_argument("--memory", choices=["sqlite", "memory"], help="memory backend (default: the deployment's)")


def run(args: argparse.Namespace) -> int:
    import anyio

    from omniact_sdk.config import load_deployment
    from omniact_sdk.errors import ConfigError
    from omniact_sdk.service.settings import is_loopback
    from omniact_sdk.session import Session
    from omniact_sdk.trace import new_run_dir

    from .server import build_server

    if args.transport == "http" and not is_loopback(args.host):
        raise ConfigError("mcp serve: the MCP endpoint has no authentication; it listens on loopback only")
    logging.basicConfig(stream=sys.stderr, level=logging.WARNING, force=True)  # stdout is the MCP wire
    deployment = load_deployment(args.config)
    memory = {"backend": args.memory, "options": {}} if args.memory and args.memory != deployment.memory.backend \
        else None
    with Session(deployment, memory=memory, runs_root=args.runs_dir) as session:
        assert session.executor is not None
        frames = new_run_dir("mcp-serve", root=session.runs_root) / "frames"
        session.executor.config = session.executor.config.model_copy(update={"frames_dir": str(frames)})
        server = build_server(session)
        if args.transport == "stdio":
            from mcp.server.stdio import stdio_server

            async def main() -> None:
                async with stdio_server() as (read, write):
                    await server.run(read, write, server.create_initialization_options())

            anyio.run(main)
        else:
            from omniact_sdk.service.server import bind_socket
            import uvicorn

            sock = bind_socket(args.host, args.port)
            print(f"omniact mcp serve: http://{args.host}:{sock.getsockname()[1]}/mcp", file=sys.stderr, flush=True)
            app = server.streamable_http_app(host=args.host)
            uvicorn.Server(uvicorn.Config(app, log_config=None, access_log=False, ws="none")).run(sockets=[sock])
    return 0
