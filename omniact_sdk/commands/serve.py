"""``omniact serve``: start a deployment once and serve requests over HTTP
(API, event stream, web console, readiness, metrics) until SIGTERM / SIGINT."""

from __future__ import annotations

import argparse
import logging
import sys

from ._common import add_config_argument

HELP = "run the deployment as a service: HTTP API, live web console, readiness, metrics (docs/service.md)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_argument(parser)
    parser.set_defaults(config="embedded")
    parser.add_argument("--host", default=None, help="address to bind (default 127.0.0.1; any other needs a "
                                                    "bearer token: $OMNIACT_SERVE_TOKEN)")
    parser.add_argument("--port", type=int, default=None, help="TCP port (default 8420; 0: any free one)")
    parser.add_argument("--runs-dir", metavar="DIR", help="where run folders go (default: $OMNIACT_RUNS_DIR or "
                                                          "~/.local/share/omniact/runs)")
    parser.add_argument("--memory", choices=["sqlite", "memory"], help="memory backend (default: the deployment's)")
    parser.add_argument("--no-monitor", action="store_true", help="physical actions without visual supervision")
    parser.add_argument("--log-format", choices=["json", "text"], default="json", help="log lines on stderr")


def run(args: argparse.Namespace) -> int:
    from ..config import load_deployment, section
    from ..service.core import Service
    from ..service.metrics import ServiceMetrics
    from ..service.server import serve
    from ..service.settings import ServeSettings

    deployment = load_deployment(args.config)
    settings = section(deployment.settings, "serve", ServeSettings)
    updates = {k: v for k, v in (("host", args.host), ("port", args.port)) if v is not None}
    settings = settings.model_copy(update=updates)
    settings.check_bind()  # before anything starts
    _log_setup(args.log_format, args.verbose)
    memory = None
    if args.memory and args.memory != deployment.memory.backend:
        memory = {"backend": args.memory, "options": {}}
    service = Service(deployment, settings=settings, runs_root=args.runs_dir, memory=memory,
                      monitor=not args.no_monitor, metrics=ServiceMetrics())
    return serve(service, host=settings.host, port=settings.port)


def _log_setup(fmt: str, verbose: int) -> None:
    from ..service.server import JsonFormatter

    handler = logging.StreamHandler(sys.stderr)
    if fmt == "json":
        handler.setFormatter(JsonFormatter())
    else:
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel({0: logging.INFO}.get(verbose, logging.DEBUG))
    for noisy in ("uvicorn.error", "amqtt", "transitions"):
        logging.getLogger(noisy).setLevel(logging.WARNING)
