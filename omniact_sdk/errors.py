"""Exceptions shared across the SDK. Each says what went wrong and what to do."""

from __future__ import annotations


class OmniActError(Exception):
    """Base of the SDK's own errors."""


class DuplicateNameError(OmniActError, ValueError):
    """A skill, driver, monitor, memory backend, planner or model client name is taken."""


class PluginError(OmniActError):
    """A plugin failed to import or register (raised only in strict mode)."""

    def __init__(self, name: str, error: str) -> None:
        super().__init__(f"plugin {name!r} failed: {error}")
        self.name = name
        self.error = error


class MissingExtraError(OmniActError, ImportError):
    """An optional heavy dependency is not installed."""

    def __init__(self, package: str, distribution: str, extra: str) -> None:
        super().__init__(
            f"{package} is not installed; install it with: pip install '{distribution}[{extra}]'"
        )
        self.package = package
        self.distribution = distribution
        self.extra = extra


class SkillCancelled(OmniActError):
    """Raised inside a skill by CancelToken.raise_if_cancelled()."""


class ConfigError(OmniActError, ValueError):
    """A deployment file is wrong; the message names the offending key."""


def require(module: str, *, distribution: str, extra: str):  # type: ignore[no-untyped-def]
    """Import an optional dependency or raise MissingExtraError naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(module, distribution, extra) from exc
