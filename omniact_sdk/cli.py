"""The ``omniact`` command. Each subcommand is a module defining ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``: the core's live in
:mod:`omniact_sdk.commands`, plugins add theirs through
``omniact_register_commands``. Modules keep their top-level imports light so
that ``omniact --help`` stays fast."""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from typing import Any, Optional, Sequence

from . import __version__
from .errors import OmniActError

# Shown first, in this order; any other command follows, sorted.
_ORDER = ("run", "demo", "serve", "plan", "check", "plugins", "drivers", "skills", "bench", "report")
log = logging.getLogger("omniact.cli")


def _command_modules() -> list[str]:
    from . import commands

    found = {m.name for m in pkgutil.iter_modules(commands.__path__) if not m.name.startswith("_")}
    return [n for n in _ORDER if n in found] + sorted(found - set(_ORDER))


def _plugin_commands(core: set[str]) -> dict[str, Any]:
    """Commands plugins register; one that cannot be loaded is skipped with a warning."""
    from .plugins import PluginHost

    out: dict[str, Any] = {}
    # Never strict here: a broken plugin is reported by the command that needs it, not by argparse.
    for name, command in PluginHost(strict=False).commands().items():
        if name in core:
            log.warning("plugin command %r ignored: the core's own command has that name", name)
            continue
        try:
            out[name] = importlib.import_module(command) if isinstance(command, str) else command
        except Exception as exc:  # a broken plugin must not break every command
            log.warning("plugin command %r skipped: %s: %s", name, type(exc).__name__, exc)
    return out


def _commands() -> dict[str, Any]:
    core = {n: importlib.import_module(f"{__package__}.commands.{n}") for n in _command_modules()}
    found = {**core, **_plugin_commands(set(core))}
    return {n: found[n] for n in [n for n in _ORDER if n in found] + sorted(set(found) - set(_ORDER))}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="omniact",
        description="OmniAct SDK: plan, execute and verify actions across web tools, "
        "smart-home devices and robots.",
    )
    parser.add_argument("--version", action="version", version=f"omniact-sdk {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in _commands().items():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = {0: logging.WARNING, 1: logging.INFO}.get(args.verbose, logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except OmniActError as exc:
        print(f"omniact {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"omniact {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `omniact skills | head`: the reader has gone; so has our output
        _drop_stdout()
        return 0
    except Exception as exc:  # a clean message; the traceback with -vv
        if args.verbose >= 2:
            raise
        print(f"omniact {args.command}: error: {type(exc).__name__}: {exc} (-vv shows the traceback)",
              file=sys.stderr)
        return 1


def _drop_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush cannot fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
