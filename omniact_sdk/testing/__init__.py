"""Helpers for testing omniact plugins: pytest fixtures (auto-loaded through the
``pytest11`` entry point), the HAL contract suite in :mod:`.hal_contract` and
mock hardware that follows its commands in :mod:`.mock_hal`."""
