"""``omniact skills``: the whole action space with each skill's strict JSON schema."""

from __future__ import annotations

import argparse
import json

from ._common import add_config_argument, add_json_argument, print_json, print_table

HELP = "list every registered skill (the planner's action space) with its JSON schema"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_json_argument(parser)
    add_config_argument(parser)
    parser.add_argument("--openai", action="store_true", help="with --json: the OpenAI 'tools' format")


def run(args: argparse.Namespace) -> int:
    from ..config import load_deployment
    from ..runtime import plugin_host

    host = plugin_host(load_deployment(args.config))
    registry = host.skills()
    if args.json:
        if args.openai:
            print_json(registry.openai_tools())
        else:
            print_json([dict(s.tool_schema(), plugin=registry.owner(s.name)) for s in registry])
        return 0
    rows = []
    for s in registry:
        params = s.parameters_schema().get("properties", {})
        rows.append([s.name, s.action_type.value if hasattr(s.action_type, "value") else str(s.action_type),
                     s.domain.value if hasattr(s.domain, "value") else str(s.domain),
                     registry.owner(s.name), ", ".join(params) or "-",
                     (s.summary().splitlines() or [""])[0][:70]])
    print_table(rows, ["SKILL", "TYPE", "DOMAIN", "PLUGIN", "PARAMETERS", "DESCRIPTION"])
    failed = [r for r in host.records() if r.status == "failed"]
    if failed:
        print(f"\n{len(failed)} plugin(s) failed to load; see `omniact plugins`: "
              + json.dumps([r.name for r in failed]))
    return 0
