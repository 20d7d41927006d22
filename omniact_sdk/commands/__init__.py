"""Subcommands of the ``omniact`` CLI, one module each (see omniact_sdk.cli)."""
