"""The bench distribution's hooks: its commands and the embedded deployment."""

from __future__ import annotations

from pathlib import Path

from omniact_sdk import hookimpl

EMBEDDED = Path(__file__).with_name("deployments") / "embedded.toml"


@hookimpl
def omniact_register_commands(register):  # type: ignore[no-untyped-def]
    register("demo", "omniact_bench.commands.demo")
    register("bench", "omniact_bench.commands.bench")


@hookimpl
def omniact_register_deployments(register):  # type: ignore[no-untyped-def]
    register("embedded", EMBEDDED)
