"""``omniact drivers``: every device driver name the installed plugins register."""

from __future__ import annotations

import argparse

from ._common import add_config_argument, add_json_argument, print_json, print_table

HELP = "list the device driver names (for [devices.NAME] driver = ...) and the plugin of each"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_json_argument(parser)
    add_config_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..config import load_deployment
    from ..plugins import resolve
    from ..runtime import plugin_host

    host = plugin_host(load_deployment(args.config))
    owners = {d: r.name for r in host.records() for d in r.provides.get("drivers", [])}
    rows = []
    for name, target in sorted(host.drivers().items()):
        try:
            cls = resolve(target)
            where, doc = f"{cls.__module__}.{cls.__qualname__}", (cls.__doc__ or "").strip().splitlines()[:1]
        except Exception as exc:  # listed with why it cannot be used
            where, doc = str(target), [f"cannot be loaded: {type(exc).__name__}: {exc}"]
        rows.append({"driver": name, "plugin": owners.get(name, "?"), "class": where,
                     "description": doc[0] if doc else ""})
    if args.json:
        print_json(rows)
    else:
        print_table([[r["driver"], r["plugin"], r["class"], r["description"][:60]] for r in rows],
                    ["DRIVER", "PLUGIN", "CLASS", "DESCRIPTION"])
    return 0
