"""``omniact check CONFIG``: validate a deployment without starting it.

Everything that can be known without connecting to a device is resolved: the
file's schema, every plugin (strict: one that fails to load is an error), each
device's driver and its validated config, the planner, the monitor and the
memory backend by name, the executor and serve settings, and which skills the
devices can serve. Nothing is connected, no broker is contacted, no model is
loaded: exit 0 means the file is consistent, not that the hardware answers."""

from __future__ import annotations

import argparse

from ._common import add_json_argument, print_json

HELP = "validate a deployment file without starting it (drivers, skills, planner, monitor, memory, settings)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", metavar="CONFIG", help="deployment file (TOML) or a registered name (embedded)")
    add_json_argument(parser)


def check(path: str) -> tuple[list[str], list[str], dict[str, object]]:
    """(problems, notes, facts) of the deployment at ``path``; problems empty means valid."""
    from ..availability import device_types, missing_devices
    from ..config import NO_MONITOR, load_deployment, section
    from ..engine import ExecutorSettings
    from ..errors import ConfigError
    from ..runtime import build_devices, plugin_host
    from ..service.settings import ServeSettings

    problems: list[str] = []
    notes: list[str] = []
    deployment = load_deployment(path)  # a schema error is raised: nothing else can be checked
    host = plugin_host(deployment)
    failed = [r for r in host.records() if r.status == "failed"]
    problems += [f"plugin {r.name!r} failed to load: {r.error}" for r in failed]
    problems += [f"skill conflict: {c}" for c in host.conflicts]
    try:
        devices = build_devices(deployment, host)  # drivers resolved, configs validated, nothing connected
    except ConfigError as exc:
        problems.append(str(exc))
        devices = {}
    for kind, table, name in (("planner", host.planners(), deployment.planner.name),
                              ("memory.backend", host.memory_backends(), deployment.memory.backend)):
        if name not in table:
            problems.append(f"{kind}: unknown {kind.split('.')[-1]} {name!r}; known: {', '.join(sorted(table))}")
    monitor = deployment.monitor.name
    if monitor != NO_MONITOR and monitor not in host.monitors():
        problems.append(f"monitor.name: unknown monitor {monitor!r}; known: "
                        f"{', '.join(sorted([*host.monitors(), NO_MONITOR]))}")
    for key, model in (("executor", ExecutorSettings), ("serve", ServeSettings)):
        try:
            section(deployment.settings, key, model)
        except ConfigError as exc:
            problems.append(str(exc))
    registry = host.skills()
    offered = list(registry)
    if devices:
        types = list(device_types(deployment, host).values())
        left_out = {s.name: missing_devices(s, types) for s in registry if missing_devices(s, types)}
        offered = [s for s in registry if s.name not in left_out]
        notes += [f"skill {n} not offered: needs {', '.join(m)}" for n, m in sorted(left_out.items())]
    if monitor == NO_MONITOR and any(getattr(s.action_type, "value", "") == "physical" for s in offered):
        notes.append('[monitor] name = "none": physical calls run without visual supervision')
    facts = {"deployment": deployment.name, "source": deployment.source, "devices": sorted(devices),
             "skills": len(offered), "planner": deployment.planner.name, "monitor": monitor,
             "memory": deployment.memory.backend}
    return problems, notes, facts


def run(args: argparse.Namespace) -> int:
    problems, notes, facts = check(args.config)
    if args.json:
        print_json({"ok": not problems, "problems": problems, "notes": notes, **facts})
        return 0 if not problems else 1
    print(f"{facts['source']}: deployment {facts['deployment']!r}: {len(facts['devices'])} device(s), "
          f"{facts['skills']} skill(s), planner {facts['planner']}, monitor {facts['monitor']}, "
          f"memory {facts['memory']}")
    for note in notes:
        print(f"  note: {note}")
    for problem in problems:
        print(f"  error: {problem}")
    print("ok" if not problems else f"{len(problems)} problem(s)")
    return 0 if not problems else 1
