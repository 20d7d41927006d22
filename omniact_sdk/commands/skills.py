"""``omniact skills``: the whole action space with each skill's strict JSON schema.

With a deployment that names devices, a skill that needs hardware the devices
do not provide (``pick_and_place`` without an arm and a gripper) is left out;
nothing is connected to find that out."""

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
    from ..availability import device_types, missing_devices
    from ..config import load_deployment
    from ..runtime import plugin_host
    from ..skills import SkillRegistry

    deployment = load_deployment(args.config)
    host = plugin_host(deployment)
    registry = host.skills()
    left_out: dict[str, list[str]] = {}
    if deployment.devices:
        types = list(device_types(deployment, host).values())
        left_out = {s.name: missing_devices(s, types) for s in registry if missing_devices(s, types)}
        if left_out:
            offered = SkillRegistry()
            for s in registry:
                if s.name not in left_out:
                    offered.register(s, owner=registry.owner(s.name))
            registry = offered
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
    if left_out:
        print("\nnot offered by this deployment's devices: "
              + "; ".join(f"{name} (needs {', '.join(need)})" for name, need in sorted(left_out.items())))
    failed = [r for r in host.records() if r.status == "failed"]
    if failed:
        print(f"\n{len(failed)} plugin(s) failed to load; see `omniact plugins`: "
              + json.dumps([r.name for r in failed]))
    return 0
