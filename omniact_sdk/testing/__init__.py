"""Helpers for testing omniact plugins: pytest fixtures (auto-loaded through the
``pytest11`` entry point) and the HAL contract suite in :mod:`.hal_contract`."""
