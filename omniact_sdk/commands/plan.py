"""``omniact plan "REQUEST"``: a dry run of the configured planner. Every call is
assumed to succeed and nothing is executed; the output is the calls it would make.

The deployment is started as ``omniact run`` starts it, so that the plan uses
the same skills and the same names (devices found on the broker, the
simulator's objects and places) that a run would; no skill is called."""

from __future__ import annotations

import argparse
import sys

from ._common import add_config_argument, add_json_argument, print_json

HELP = "dry run: print the skill calls the planner would make for a request (nothing is executed)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("request", help='what the user asks, e.g. "go to the entrance and check the umbrella"')
    add_json_argument(parser)
    add_config_argument(parser)
    parser.set_defaults(config="embedded")  # as omniact run: the same deployment, the same names
    parser.add_argument("--planner", metavar="NAME", default=None,
                        help="planner to use instead of the deployment's [planner] (e.g. intent, llm)")
    parser.add_argument("--max-steps", type=int, default=64, help="stop a planner that does not finish (64)")


def run(args: argparse.Namespace) -> int:
    from ..config import load_deployment
    from ..errors import ConfigError
    from ..planners.dry_run import dry_run
    from ..runtime import Runtime, plugin_host

    deployment = load_deployment(args.config)
    planners = plugin_host(deployment).planners()
    name = args.planner or deployment.planner.name
    if name not in planners:
        known = ", ".join(sorted(planners)) or "none"
        raise ConfigError(f"planner.name: unknown planner {name!r}; known: {known}")
    options = dict(deployment.planner.options) if name == deployment.planner.name else {}
    try:
        planner = planners[name](**options)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"planner.options: {exc}") from None
    with Runtime(deployment) as runtime:  # the names a run would see, from the started plugins
        result = dry_run(planner, args.request, runtime.registry, world=runtime.world_names(),
                         max_steps=args.max_steps)
    if args.json:
        print_json(result.as_json())
    else:
        for number, call in enumerate(result.calls, 1):
            params = ", ".join(f"{k}={v!r}" for k, v in call.parameters.items())
            kind = call.action_type.value if call.action_type is not None else ""
            print(f"{number}. {call.action}({params})" + (f"  [{kind}]" if kind else ""))
        if not result.calls and result.question is None:
            print("(no calls: the planner considers the task complete)")
    if result.question is not None:
        print(f"omniact plan: the planner needs input: {result.question}", file=sys.stderr)
        return 1
    return 0
