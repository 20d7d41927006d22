"""A started deployment: plugins, skills, live devices, shared resources, and
the components (planner, memory, monitor) the deployment file names.

    with Runtime(load_deployment("home.toml")) as rt:
        ctx = rt.context()
        ...

Start order: plugins -> skills -> devices (configure, activate) ->
``omniact_runtime_started`` hook. Stop order is the reverse; everything that
was started is stopped even when a later step fails.
"""

from __future__ import annotations

import logging
import inspect
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional

from .config import Deployment
from .errors import ConfigError, OmniActError
from .skills import CancelToken, SkillContext

if TYPE_CHECKING:
    from .hal.device import Device
    from .plugins import PluginHost
    from .skills import SkillRegistry
    from .world import WorldNames

log = logging.getLogger("omniact.runtime")

__all__ = ["Runtime", "StartupError", "build_devices", "plugin_host"]


class StartupError(OmniActError):
    """A deployment could not start; the message names the device or plugin."""


def plugin_host(deployment: Deployment, **overrides: Any) -> "PluginHost":
    """A plugin host honouring the deployment's ``[plugins]`` section (keywords override it)."""
    from .plugins import PluginHost

    p = deployment.plugins
    kwargs: dict[str, Any] = dict(blocked=p.block, only=p.only, strict=p.strict or None, autoload=p.autoload)
    kwargs.update(overrides)
    return PluginHost(**kwargs)


def build_devices(deployment: Deployment, host: "PluginHost") -> dict[str, "Device"]:
    """Instantiate (not connect) every enabled device with its driver's validated config."""
    from pydantic import ValidationError

    from .config import _format
    from .plugins import resolve

    drivers = host.drivers()
    devices: dict[str, "Device"] = {}
    for name, entry in deployment.devices.items():
        if not entry.enabled:
            continue
        key = f"devices.{name}"
        if entry.driver not in drivers:
            known = ", ".join(sorted(drivers)) or "none (is the plugin installed and not blocked?)"
            failed = [f"{r.name} ({r.error})" for r in host.records() if r.status == "failed"]
            hint = ("; a plugin that failed to load may have provided it (a plugin whose hook fails loses "
                    "everything it registers): " + "; ".join(failed)) if failed else ""
            raise ConfigError(f"{key}.driver: unknown driver {entry.driver!r}; known: {known}{hint}")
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


class Runtime:
    def __init__(self, deployment: Optional[Deployment] = None, *, host: Optional["PluginHost"] = None) -> None:
        self.deployment = deployment or Deployment()
        self.host = host or plugin_host(self.deployment)
        self.settings: dict[str, dict[str, Any]] = self.deployment.settings
        self.resources: dict[str, Any] = {}
        self._added_names = _empty_world()
        self.devices: dict[str, "Device"] = {}
        self.registry: "SkillRegistry" = self.host.skills()
        self._closers: list[Callable[[], Any]] = []
        self._started = False

    # -- lifecycle ---------------------------------------------------------
    def start(self) -> "Runtime":
        if self._started:
            return self
        self._started = True
        try:
            self.devices = build_devices(self.deployment, self.host)
            for name, dev in self.devices.items():
                try:
                    dev.configure()
                    dev.activate()
                except Exception as exc:
                    raise StartupError(f"device {name!r} ({type(dev).__name__}) failed to start: {exc}") from exc
            self._call_started_hooks()
        except BaseException:
            self.close()
            raise
        return self

    def _call_started_hooks(self) -> None:
        """``omniact_runtime_started``, plugin by plugin in pluggy's order, so that a
        failure names the plugin that raised."""
        for impl in reversed(self.host.pm.hook.omniact_runtime_started.get_hookimpls()):
            try:
                impl.function(*[{"runtime": self}[a] for a in impl.argnames])
            except Exception as exc:
                raise StartupError(f"plugin {impl.plugin_name!r}: omniact_runtime_started failed: "
                                   f"{type(exc).__name__}: {exc}") from exc

    def on_close(self, callback: Callable[[], Any]) -> None:
        """Run ``callback`` when the runtime closes (last registered, first run)."""
        self._closers.append(callback)

    def close(self) -> None:
        try:
            self.host.pm.hook.omniact_runtime_stopping(runtime=self)
        except Exception:
            log.exception("omniact_runtime_stopping failed")
        while self._closers:
            fn = self._closers.pop()
            try:
                fn()
            except Exception:
                log.exception("clean-up callback %r failed", fn)
        for name, dev in reversed(list(self.devices.items())):
            try:
                dev.shutdown()
            except Exception:
                log.exception("device %s failed to shut down", name)
        for key, res in list(self.resources.items()):
            close = getattr(res, "close", None)
            if callable(close):
                try:
                    close()
                except Exception:
                    log.exception("resource %s failed to close", key)
        self.resources.clear()

    def __enter__(self) -> "Runtime":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- what skills and planners get -----------------------------------------
    def context(self, *, cancel: Optional[CancelToken] = None,
                on_progress: Optional[Callable[[float, str], None]] = None,
                deadline: Optional[float] = None) -> SkillContext:
        """A skill context over this deployment's devices, settings and resources."""
        ctx = SkillContext(devices=self.devices, settings=self.settings, resources=self.resources,
                           on_progress=on_progress, deadline=deadline)
        if cancel is not None:
            ctx.cancel = cancel
        return ctx

    def add_world_names(self, names: "WorldNames | Mapping[str, list[str]]") -> None:
        """Names the caller knows on top of what plugins contribute (a task suite's
        aliases): an entry sharing a name with a contributed one lends it its aliases."""
        from .world import WorldNames

        self._added_names.lend_aliases(names if isinstance(names, WorldNames) else WorldNames.from_mapping(names))

    def world(self) -> "WorldNames":
        """Names for planner grounding: what plugins contribute (``omniact_world_names``,
        combined without verbatim duplicates), the names added with
        :meth:`add_world_names`, then ``[settings.world]``, which replaces a key entirely."""
        from .world import WorldNames

        names = WorldNames()
        for part in reversed(self.host.pm.hook.omniact_world_names(runtime=self)):  # registration order
            names.extend(part if isinstance(part, WorldNames) else WorldNames.from_mapping(part))
        names.lend_aliases(self._added_names)
        table = self.settings.get("world") or {}
        for key, value in table.items():
            if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
                raise ConfigError(f"settings.world.{key}: expected a list of names")
        return names.replace(table)

    def world_names(self) -> dict[str, list[str]]:
        """:meth:`world` as the ``{key: [entries]}`` dict planners take."""
        return self.world().as_dict()

    # -- components named by the deployment file ------------------------------
    def _component(self, kind: str, table: dict[str, Any], name: str, options: dict[str, Any]) -> Any:
        if name not in table:
            known = ", ".join(sorted(table)) or "none"
            raise ConfigError(f"{kind}.name: unknown {kind} {name!r}; known: {known}")
        return table[name](**options)

    def make_planner(self, name: Optional[str] = None, **options: Any) -> Any:
        """The deployment's planner, or the one ``name`` picks (then the deployment's
        ``[planner] options``, written for its own planner, do not apply)."""
        section = self.deployment.planner
        name = name or section.name
        base = section.options if name == section.name else {}
        return self._component("planner", self.host.planners(), name, {**base, **options})

    def monitor_calibration(self) -> Optional[Mapping[str, Any]]:
        """The calibration a plugin provides for this deployment's cameras
        (``omniact_monitor_calibration``, first answer wins), or None."""
        return self.host.pm.hook.omniact_monitor_calibration(runtime=self)

    def make_monitor(self, name: Optional[str] = None, **options: Any) -> Any:
        """The deployment's monitor. A monitor whose factory takes a ``calibration``
        keyword gets the one a plugin provides, unless the options give their own.
        ``name = "none"`` gives None: no monitor."""
        from .config import NO_MONITOR

        section = self.deployment.monitor
        name = name or section.name
        if name == NO_MONITOR:
            return None
        table = self.host.monitors()
        opts = {**section.options, **options}
        if name in table and "calibration" not in opts and _takes(table[name], "calibration"):
            calibration = self.monitor_calibration()
            if calibration is not None:
                opts["calibration"] = calibration
        return self._component("monitor", table, name, opts)

    def make_memory(self, **overrides: Any) -> Any:
        """Open the deployment's memory (``[memory]``) and share it as
        ``resources["memory"]`` so that skills such as ``store_memory`` find it."""
        from .memory import open_memory

        m = self.deployment.memory
        kwargs: dict[str, Any] = dict(backend=m.backend, strategy=m.strategy, budget_tokens=m.budget_tokens,
                                      options=dict(m.options))
        kwargs.update(overrides)
        try:
            memory = open_memory(self.host, **kwargs)
        except ValueError as exc:
            raise ConfigError(f"memory: {exc}") from None
        except TypeError as exc:  # options the backend does not take
            raise ConfigError(f"memory.options: {exc} (backend {kwargs.get('backend')!r})") from None
        self.resources["memory"] = memory
        return memory


def _empty_world() -> "WorldNames":
    from .world import WorldNames

    return WorldNames()


def _takes(factory: Callable[..., Any], keyword: str) -> bool:
    """Whether ``factory`` names ``keyword`` as a parameter (``**options`` alone does not count)."""
    try:
        params = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return False
    p = params.get(keyword)
    return p is not None and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
