"""Which skills a deployment's devices can serve, known without connecting to
any of them: a skill's ``requires`` (HAL interfaces) against the classes of
the drivers its ``[devices]`` table names."""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterable

from .errors import ConfigError

if TYPE_CHECKING:
    from .config import Deployment
    from .plugins import PluginHost
    from .skills import Skill

__all__ = ["device_types", "missing_devices", "offered"]


def device_types(deployment: "Deployment", host: "PluginHost") -> dict[str, type]:
    """The driver class of every enabled device, by device name. Imports the
    driver modules but builds and connects nothing."""
    from .plugins import resolve

    drivers = host.drivers()
    out: dict[str, type] = {}
    for name, entry in deployment.devices.items():
        if not entry.enabled:
            continue
        if entry.driver not in drivers:
            known = ", ".join(sorted(drivers)) or "none (is the plugin installed and not blocked?)"
            raise ConfigError(f"devices.{name}.driver: unknown driver {entry.driver!r}; known: {known}")
        try:
            out[name] = resolve(drivers[entry.driver])
        except (ImportError, AttributeError) as exc:
            raise ConfigError(f"devices.{name}.driver: {entry.driver!r} cannot be loaded: {exc}") from exc
    return out


def missing_devices(skill: "Skill", types: Iterable[type]) -> list[str]:
    """The interfaces ``skill`` requires that none of ``types`` implements."""
    have = list(types)
    return [req.__name__ for req in getattr(skill, "requires", ())
            if not any(isinstance(t, type) and issubclass(t, req) for t in have)]


def offered(skill: "Skill", types: Iterable[type]) -> bool:
    return not missing_devices(skill, types)
