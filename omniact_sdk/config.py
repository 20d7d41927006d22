"""The deployment file: which plugins, devices, planner, monitor and memory a
deployment uses, and their settings. TOML, validated with pydantic; every error
names the offending key (``devices.arm.config.limits.max_tcp_speed: ...``).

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
from typing import TYPE_CHECKING, Any, Mapping, Optional, TypeVar, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

if TYPE_CHECKING:
    from .hal.device import Device
    from .plugins import PluginHost

M = TypeVar("M", bound=BaseModel)

__all__ = ["Deployment", "DeviceEntry", "load_deployment", "named_deployment", "parse_deployment", "section"]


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
    monitor: ComponentSection = Field(default_factory=lambda: ComponentSection(name="fast"))
    memory: MemorySection = Field(default_factory=MemorySection)
    source: Optional[str] = Field(default=None, exclude=True)

    def plugin_host(self, **overrides: Any) -> "PluginHost":
        """A plugin host honouring the ``[plugins]`` section."""
        from .plugins import PluginHost

        p = self.plugins
        kwargs: dict[str, Any] = dict(blocked=p.block, only=p.only, strict=p.strict or None, autoload=p.autoload)
        kwargs.update(overrides)
        return PluginHost(**kwargs)

    def build_devices(self, host: "PluginHost") -> dict[str, "Device"]:
        """Instantiate (not connect) every enabled device with its validated config."""
        drivers = host.drivers()
        devices: dict[str, "Device"] = {}
        for name, entry in self.devices.items():
            if not entry.enabled:
                continue
            key = f"devices.{name}"
            if entry.driver not in drivers:
                known = ", ".join(sorted(drivers)) or "none (is the plugin installed and not blocked?)"
                raise ConfigError(f"{key}.driver: unknown driver {entry.driver!r}; known: {known}")
            from .plugins import resolve

            try:
                cls = resolve(drivers[entry.driver])
            except (ImportError, AttributeError) as exc:
                raise ConfigError(f"{key}.driver: {entry.driver!r} cannot be loaded: {exc}") from exc
            config_model = getattr(cls, "Config", None)
            try:
                config = config_model.model_validate(entry.config) if config_model is not None else entry.config
            except ValidationError as exc:
                raise ConfigError(_format(f"{key}.config", exc)) from None
            devices[name] = cls(config, name=name)
        return devices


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
