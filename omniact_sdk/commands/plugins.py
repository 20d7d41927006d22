"""``omniact plugins``: every plugin found, with its status and error."""

from __future__ import annotations

import argparse

from ._common import add_config_argument, add_json_argument, print_json, print_table

HELP = "list the plugins found through entry points, their status and errors"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_json_argument(parser)
    add_config_argument(parser)
    parser.add_argument("--strict", action="store_true", help="fail if any plugin fails to load")


def run(args: argparse.Namespace) -> int:
    from ..config import load_deployment
    from ..runtime import plugin_host

    deployment = load_deployment(args.config)
    host = plugin_host(deployment, strict=True if args.strict else None)
    records = host.records()
    if args.json:
        print_json([r.as_dict() for r in records])
    else:
        rows = [
            [r.name, r.distribution, r.version, r.entry_point, r.status,
             ", ".join(f"{len(v)} {k}" for k, v in r.provides.items()) or "-", r.error or ""]
            for r in records
        ]
        print_table(rows, ["NAME", "DISTRIBUTION", "VERSION", "ENTRY POINT", "STATUS", "PROVIDES", "ERROR"])
    return 0
