"""Exceptions shared across the SDK. Each says what went wrong and what to do."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

if TYPE_CHECKING:
    from .actions import ResultCode, SkillResult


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


class SkillFailure(OmniActError):
    """An expected failure inside a skill, carrying the result code it becomes:
    raise it from deep inside a skill (a driver call, a tool provider) and the
    skill, or the executor for one that does not catch it, answers
    ``SkillResult.failure(code, message, **data)`` instead of a crash."""

    def __init__(self, code: "ResultCode", message: str, **data: Any) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
        self.data = data

    def to_result(self, message: Optional[str] = None, **extra: Any) -> "SkillResult":
        """The result this failure stands for (``extra`` adds data; ``message`` replaces the text)."""
        from .actions import SkillResult

        return SkillResult.failure(self.code, self.message if message is None else message, **{**extra, **self.data})


class SkillCancelled(OmniActError):
    """Raised inside a skill by CancelToken.raise_if_cancelled()."""


class CallAlreadyReported(SkillCancelled):
    """An action attempted for a call whose result was already reported (it
    timed out, or was cancelled by an emergency stop): refused, so that a call
    reported with a code never acts afterwards."""


class ConfigError(OmniActError, ValueError):
    """A deployment file is wrong; the message names the offending key."""


def require(module: str, *, distribution: str, extra: str):  # type: ignore[no-untyped-def]
    """Import an optional dependency or raise MissingExtraError naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(module, distribution, extra) from exc
