"""The deployment file: which plugins, devices, planner, monitor and memory a
deployment uses, and their settings. TOML, validated with pydantic; every error
names the offending key (``devices.arm.config.limits.max_tcp_speed: ...``).
Pure data: the plugin host and the devices are built by :mod:`omniact_sdk.runtime`.

Example::

    [plugins]
    block = ["web_tools.geocode"]      # entry-point names or globs

    [devices.arm]
    driver = "sim_mujoco.arm"
    config = { default_tcp_speed = 0.1 }

    [settings.mqtt]                    # free-form, read by the plugin that owns it
    url = "mqtt://127.0.0.1:1883"

    [planner]
    name = "intent"

    [memory]
    backend = "sqlite"
    options = { path = "~/.local/share/omniact/memory.db" }
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Mapping, Optional, TypeVar, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

M = TypeVar("M", bound=BaseModel)

#: ``[monitor] name = "none"``: physical calls run without visual supervision (a camera-less deployment).
NO_MONITOR = "none"

__all__ = ["NO_MONITOR", "Deployment", "DeviceEntry", "load_deployment", "named_deployment", "parse_deployment", "section"]


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PluginsSection(_Closed):
    block: list[str] = Field(default_factory=list, description="entry-point names or globs not to load")
    only: Optional[list[str]] = Field(default=None, description="if set, load only these (globs)")
    strict: bool = Field(default=False, description="a failing plugin is an error")
    autoload: bool = True


class DeviceEntry(_Closed):
    driver: str = Field(min_length=1, description="a driver name registered by a plugin")
    config: dict[str, Any] = Field(default_factory=dict)
    enabled: bool = True


class ComponentSection(_Closed):
    name: str
    options: dict[str, Any] = Field(default_factory=dict)


class MemorySection(_Closed):
    backend: str = "sqlite"
    strategy: str = "full"
    budget_tokens: int = Field(default=4000, ge=256)
    options: dict[str, Any] = Field(default_factory=dict)


class Deployment(_Closed):
    """A validated deployment file."""

    name: str = "default"
    plugins: PluginsSection = Field(default_factory=PluginsSection)
    devices: dict[str, DeviceEntry] = Field(default_factory=dict)
    settings: dict[str, dict[str, Any]] = Field(default_factory=dict)
    planner: ComponentSection = Field(default_factory=lambda: ComponentSection(name="intent"))
    monitor: ComponentSection = Field(default_factory=lambda: ComponentSection(name="fast"),
                                      description='the monitor; name = "none" for no visual supervision')
    memory: MemorySection = Field(default_factory=MemorySection)
    source: Optional[str] = Field(default=None, exclude=True)


def _format(prefix: str, exc: ValidationError) -> str:
    lines = []
    for err in exc.errors(include_url=False):
        loc = ".".join(str(p) for p in err.get("loc", ()))
        path = f"{prefix}.{loc}" if prefix and loc else (prefix or loc)
        msg = err.get("msg", "invalid")
        if err.get("type") == "extra_forbidden":
            msg = "unknown key (check the spelling)"
        lines.append(f"{path}: {msg}")
    return "; ".join(lines)


def section(settings: Mapping[str, Any], key: str, model: type[M]) -> M:
    """Validate one ``[settings.KEY]`` table with a plugin's own model."""
    try:
        return model.model_validate(dict(settings.get(key) or {}))
    except ValidationError as exc:
        raise ConfigError(_format(f"settings.{key}", exc)) from None


def parse_deployment(data: Union[str, Mapping[str, Any]], *, source: Optional[str] = None) -> Deployment:
    """Validate a deployment given as TOML text or an already-parsed mapping."""
    if isinstance(data, str):
        try:
            data = tomllib.loads(data)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{source or 'deployment'}: not valid TOML: {exc}") from None
    try:
        dep = Deployment.model_validate(dict(data))
    except ValidationError as exc:
        raise ConfigError(f"{source + ': ' if source else ''}{_format('', exc)}") from None
    dep.source = source
    return dep


def load_deployment(path: Union[str, Path, None] = None) -> Deployment:
    """Read a deployment file; ``None`` gives a bare deployment (core skills only)
    and a bare name such as ``"embedded"`` the deployment a plugin registered
    under that name (``omniact_register_deployments``; ``embedded``, the
    simulated robots and home, comes with ``omniact-bench``)."""
    if path is None:
        return Deployment()
    p = Path(path).expanduser()
    if isinstance(path, str) and not p.exists() and _is_name(path):
        p = named_deployment(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"deployment file not found: {p}") from None
    except OSError as exc:
        raise ConfigError(f"cannot read deployment file {p}: {exc}") from None
    return parse_deployment(text, source=str(p))


def _is_name(text: str) -> bool:
    return bool(text) and "/" not in text and "\\" not in text and not text.endswith(".toml")


def named_deployment(name: str) -> Path:
    """The file of a deployment registered under ``name`` by an installed plugin."""
    from .plugins import PluginHost

    known = PluginHost().deployments()
    if name not in known:
        hint = ("; the embedded default ships with omniact-bench (pip install -e plugins/bench)"
                if name == "embedded" else "")
        raise ConfigError(f"no deployment file {name!r} and no installed plugin registers a deployment of "
                          f"that name (known: {', '.join(sorted(known)) or 'none'}){hint}")
    return known[name]
