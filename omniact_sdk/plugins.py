"""The plugin host: one object that owns a pluggy manager, finds plugins through
the ``omniact`` entry-point group (lazily, once) and calls the hooks by keyword.

Environment variables (read when a host is made):

``OMNIACT_BLOCK_PLUGINS``
    comma-separated entry-point names or globs never loaded (``web_tools.geocode,iot_mqtt.*``).
``OMNIACT_DISABLE_PLUGIN_AUTOLOAD``
    ``1``: load no entry points; only built-ins and explicitly registered plugins.
``OMNIACT_STRICT_PLUGINS``
    ``1``: a plugin that fails to import or register raises instead of being skipped.
"""

from __future__ import annotations

import fnmatch
import logging
import os
import traceback
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Optional, Sequence

import pluggy

from . import hookspecs
from .errors import DuplicateNameError, PluginError

if TYPE_CHECKING:
    from .physical.strategies import SkillStrategy
    from .skills import SkillRegistry

__all__ = ["ENTRY_POINT_GROUP", "PluginHost", "PluginRecord", "SkillConflict", "hookimpl", "make_plugin_host"]

ENTRY_POINT_GROUP = "omniact"
ENV_BLOCK = "OMNIACT_BLOCK_PLUGINS"
ENV_NO_AUTOLOAD = "OMNIACT_DISABLE_PLUGIN_AUTOLOAD"
ENV_STRICT = "OMNIACT_STRICT_PLUGINS"

hookimpl = pluggy.HookimplMarker("omniact")
log = logging.getLogger("omniact.plugins")

_BUILTINS = ("omniact_sdk.builtin", "omniact_sdk.memory.plugin", "omniact_sdk.planners.plugin",
             "omniact_sdk.monitors.plugin", "omniact_sdk.physical.plugin")


def _truthy(value: Optional[str]) -> bool:
    return (value or "").strip().lower() in ("1", "true", "yes", "on")


def _split(value: Optional[str]) -> list[str]:
    return [part.strip() for part in (value or "").split(",") if part.strip()]


@dataclass
class PluginRecord:
    """What ``omniact plugins`` shows for one plugin."""

    name: str
    distribution: str = ""
    version: str = ""
    entry_point: str = ""
    status: str = "pending"  # loaded | builtin | registered | blocked | failed | conflict
    error: Optional[str] = None
    provides: dict[str, list[str]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class SkillConflict:
    """A skill name or alias claimed by more than one plugin. ``kept`` is the
    built-in that keeps it, or None: then no claimant offers it."""

    label: str
    owners: tuple[str, ...]
    kept: Optional[str] = None

    def __str__(self) -> str:
        owners = " and ".join(self.owners)
        if self.kept is not None:
            others = ", ".join(o for o in self.owners if o != self.kept)
            return (f"skill {self.label!r} belongs to the built-in {self.kept}; the one from {others} is not offered "
                    "(a plugin cannot replace a core skill)")
        return (f"skill {self.label!r} is claimed by {owners}: neither is offered; block the one you do not want "
                f"([plugins] block in the deployment, or {ENV_BLOCK})")


class PluginHost:
    """Owns the plugin manager of one deployment (no global state)."""

    def __init__(
        self,
        *,
        autoload: Optional[bool] = None,
        blocked: Optional[Iterable[str]] = None,
        only: Optional[Iterable[str]] = None,
        strict: Optional[bool] = None,
        builtins: bool = True,
        entry_points: Optional[Sequence[metadata.EntryPoint]] = None,
        environ: Optional[Mapping[str, str]] = None,
    ) -> None:
        env = os.environ if environ is None else environ
        self.autoload = (not _truthy(env.get(ENV_NO_AUTOLOAD))) if autoload is None else autoload
        self.blocked = list(blocked or ()) + _split(env.get(ENV_BLOCK))
        self.only = list(only) if only is not None else None
        self.strict = _truthy(env.get(ENV_STRICT)) if strict is None else strict
        self._entry_points = entry_points
        self.pm = pluggy.PluginManager("omniact")
        self.pm.add_hookspecs(hookspecs)
        self._records: dict[str, PluginRecord] = {}
        self._loaded = False
        self.conflicts: list[SkillConflict] = []  # filled by skills()
        self._warned: set[SkillConflict] = set()
        if builtins:
            for i, modname in enumerate(_BUILTINS):
                module = __import__(modname, fromlist=["_"])
                # the first built-in is "core"; later ones are named after their subpackage
                name = "core" if i == 0 else "core." + modname.split(".")[1]
                self._register(module, PluginRecord(name=name, distribution="omniact-sdk",
                                                    version=_version("omniact-sdk"), entry_point=modname,
                                                    status="builtin"))

    # -- registration ------------------------------------------------------
    def register(self, plugin: object, name: str) -> None:
        """Add a plugin object by hand (tests, embedding). Duplicate names are errors."""
        self._register(plugin, PluginRecord(name=name, entry_point=repr(plugin), status="registered"))

    def _register(self, plugin: object, record: PluginRecord) -> None:
        if record.name in self._records and self._records[record.name].status not in ("blocked", "failed"):
            raise DuplicateNameError(f"a plugin named {record.name!r} is already registered")
        try:
            self.pm.register(plugin, name=record.name)
        except ValueError as exc:  # pluggy: duplicate plugin object or name
            raise DuplicateNameError(f"plugin {record.name!r}: {exc}") from None
        self._records[record.name] = record

    def unregister(self, name: str) -> None:
        self.pm.unregister(name=name)
        self._records.pop(name, None)

    def is_blocked(self, name: str) -> bool:
        if any(fnmatch.fnmatchcase(name, pat) for pat in self.blocked):
            return True
        return self.only is not None and not any(fnmatch.fnmatchcase(name, pat) for pat in self.only)

    # -- discovery ---------------------------------------------------------
    def load_entry_points(self) -> None:
        """Import every ``omniact`` entry point once; failures are recorded, not raised
        (unless strict)."""
        if self._loaded:
            return
        self._loaded = True
        if not self.autoload:
            return
        eps = self._entry_points
        if eps is None:
            eps = sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name)
        for ep in eps:
            dist = getattr(ep, "dist", None)
            record = PluginRecord(
                name=ep.name,
                distribution=dist.metadata["Name"] if dist is not None else "",
                version=dist.version if dist is not None else "",
                entry_point=ep.value,
            )
            if ep.name in self._records and self._records[ep.name].status != "failed":
                self._fail(record, f"duplicate plugin name (also provided by {self._records[ep.name].entry_point})")
                continue
            if self.is_blocked(ep.name):
                record.status = "blocked"
                self._records[ep.name] = record
                continue
            try:
                plugin = ep.load()
            except Exception as exc:  # a broken plugin must not take the process down
                self._fail(record, f"import failed: {type(exc).__name__}: {exc}", exc)
                continue
            record.status = "loaded"
            try:
                self._register(plugin, record)
            except Exception as exc:
                self._fail(record, f"registration failed: {exc}", exc)

    def _fail(self, record: PluginRecord, error: str, exc: Optional[BaseException] = None) -> None:
        record.status = "failed"
        record.error = error
        self._records[record.name] = record
        if exc is not None:
            log.debug("plugin %s failed:\n%s", record.name, "".join(traceback.format_exception(exc)))
        log.warning("omniact plugin %r skipped: %s", record.name, error)
        if self.strict:
            raise PluginError(record.name, error) from exc

    def records(self) -> list[PluginRecord]:
        self.load_entry_points()
        self.skills()  # settles skill conflicts into the records (raises in strict mode)
        self._collect_provides()
        return sorted(self._records.values(), key=lambda r: (r.status != "builtin", r.name))

    # -- hook calls --------------------------------------------------------
    def _call_register_hook(self, hook_name: str, register: Callable[..., None]) -> None:
        """Call one registration hook plugin by plugin so that a failing plugin
        loses only its own contributions (all-or-nothing per plugin)."""
        self.load_entry_points()
        hook = getattr(self.pm.hook, hook_name)
        for impl in hook.get_hookimpls():  # registration order: built-ins first
            staged: list[tuple[Any, ...]] = []

            def stage(*args: Any, _staged: list = staged) -> None:
                _staged.append(args)

            try:
                impl.function(register=stage)
                for args in staged:
                    register(impl.plugin_name, *args)
            except Exception as exc:
                record = self._records.get(impl.plugin_name) or PluginRecord(name=impl.plugin_name)
                self._fail(record, f"{hook_name} raised {type(exc).__name__}: {exc}", exc)
                self.pm.unregister(name=impl.plugin_name)

    def _named(self, hook_name: str, kind: str) -> dict[str, Callable[..., Any]]:
        out: dict[str, Callable[..., Any]] = {}
        owners: dict[str, str] = {}

        def add(owner: str, name: str, factory: Callable[..., Any]) -> None:
            if not isinstance(name, str) or not name:
                raise ValueError(f"{kind} name must be a non-empty string, got {name!r}")
            if not callable(factory) and not (isinstance(factory, str) and ":" in factory):
                raise TypeError(f"{kind} {name!r}: give a callable or a 'module:Name' reference")
            if name in out:
                raise DuplicateNameError(f"{kind} {name!r} from {owner} is already registered by {owners[name]}")
            out[name] = factory
            owners[name] = owner

        self._call_register_hook(hook_name, add)
        return out

    def skills(self) -> "SkillRegistry":
        """A fresh registry holding every skill of every active plugin.

        Skill names and aliases are first-come only when nothing else claims
        them: a built-in keeps its names (a plugin claiming one has that skill
        withheld), and a name two plugins claim is offered by neither. Each
        clash is a :class:`SkillConflict` in :attr:`conflicts`, shown in the
        claimants' records (status ``conflict``), and in strict mode a
        :class:`PluginError`."""
        from .skills import SkillRegistry, checked_skill

        while True:
            claims: list[tuple[str, Any]] = []
            failed_before = self._failed_count()

            def claim(owner: str, item: Any) -> None:
                obj = checked_skill(item)
                if any(o == owner and s.name == obj.name for o, s in claims):
                    raise DuplicateNameError(f"skill {obj.name!r} is registered twice by {owner}")
                claims.append((owner, obj))

            self._call_register_hook("omniact_register_skills", claim)
            if self._failed_count() != failed_before:
                continue  # a plugin failed half-way: collect again without it
            registry = SkillRegistry()
            for owner, obj in self._settle(claims):
                registry.register(obj, owner=owner)
            return registry

    def _settle(self, claims: list[tuple[str, Any]]) -> list[tuple[str, Any]]:
        """The claims that may be registered; clashes become conflicts (see :meth:`skills`)."""
        builtin = {n for n, r in self._records.items() if r.status == "builtin"}
        holders: dict[str, list[str]] = {}
        for owner, obj in claims:
            for label in dict.fromkeys((obj.name, *obj.aliases)):
                holders.setdefault(label, [])
                if owner not in holders[label]:
                    holders[label].append(owner)
        self.conflicts = []
        kept: list[tuple[str, Any]] = []
        for owner, obj in claims:
            contested = [lb for lb in dict.fromkeys((obj.name, *obj.aliases)) if len(holders[lb]) > 1]
            core_keeps = owner in builtin and all(len([o for o in holders[lb] if o in builtin]) == 1
                                                 for lb in contested)
            if not contested or core_keeps:
                kept.append((owner, obj))
                continue
            for label in contested:
                owners = holders[label]
                core = [o for o in owners if o in builtin]
                conflict = SkillConflict(label, tuple(owners), core[0] if len(core) == 1 else None)
                if conflict not in self.conflicts:
                    self.conflicts.append(conflict)
        for conflict in self.conflicts:
            for owner in conflict.owners:
                rec = self._records.get(owner)
                if rec is not None and rec.status != "builtin":
                    rec.status = "conflict"
                    rec.error = "; ".join(str(c) for c in self.conflicts if owner in c.owners)
            if conflict not in self._warned:
                self._warned.add(conflict)
                log.warning("omniact skill conflict: %s", conflict)
        if self.strict and self.conflicts:
            first = self.conflicts[0]
            raise PluginError(next(o for o in first.owners if o != first.kept), str(first))
        return kept

    def _failed_count(self) -> int:
        return sum(r.status == "failed" for r in self._records.values())

    def drivers(self) -> dict[str, Callable[..., Any]]:
        return self._stable("omniact_register_drivers", "driver")

    def monitors(self) -> dict[str, Callable[..., Any]]:
        return self._stable("omniact_register_monitors", "monitor")

    def memory_backends(self) -> dict[str, Callable[..., Any]]:
        return self._stable("omniact_register_memory_backends", "memory backend")

    def planners(self) -> dict[str, Callable[..., Any]]:
        return self._stable("omniact_register_planners", "planner")

    def model_clients(self) -> dict[str, Callable[..., Any]]:
        return self._stable("omniact_register_model_clients", "model client")

    def detectors(self) -> dict[str, Callable[..., Any]]:
        return self._stable("omniact_register_detectors", "detector")

    def skill_strategies(self) -> list["SkillStrategy"]:
        """Every physical-skill strategy, in registration order (built-ins first)."""
        while True:
            failed_before = self._failed_count()
            out: list["SkillStrategy"] = []
            seen: dict[tuple[str, str], str] = {}

            def add(owner: str, strategy: Any) -> None:
                from .physical.strategies import SkillStrategy

                if not isinstance(strategy, SkillStrategy):
                    raise TypeError(f"a skill strategy must be a SkillStrategy instance, got {strategy!r}")
                key = (strategy.skill, strategy.name)
                if key in seen:
                    raise DuplicateNameError(f"{strategy.skill} strategy {strategy.name!r} from {owner} is "
                                             f"already registered by {seen[key]}")
                seen[key] = owner
                out.append(strategy)

            self._call_register_hook("omniact_register_skill_strategies", add)
            if self._failed_count() == failed_before:
                return out

    def commands(self) -> dict[str, Any]:
        """CLI subcommands from ``omniact_register_commands``: {name: module, object or dotted path}."""
        return self._stable_items("omniact_register_commands", "command", _check_command)

    def simulators(self) -> dict[str, Any]:
        """Simulators from ``omniact_register_simulators``: {name: Simulator}."""
        return self._stable_items("omniact_register_simulators", "simulator", _check_simulator)

    def deployments(self) -> dict[str, Path]:
        """Named deployment files from ``omniact_register_deployments``: {name: path}."""
        return {name: Path(path) for name, path in
                self._stable_items("omniact_register_deployments", "deployment", _check_path).items()}

    def _stable_items(self, hook_name: str, kind: str, check: Callable[[str, Any], None]) -> dict[str, Any]:
        while True:
            failed_before = self._failed_count()
            out: dict[str, Any] = {}
            owners: dict[str, str] = {}

            def add(owner: str, name: str, item: Any) -> None:
                if not isinstance(name, str) or not name:
                    raise ValueError(f"{kind} name must be a non-empty string, got {name!r}")
                check(name, item)
                if name in out:
                    raise DuplicateNameError(f"{kind} {name!r} from {owner} is already registered by {owners[name]}")
                out[name], owners[name] = item, owner

            self._call_register_hook(hook_name, add)
            if self._failed_count() == failed_before:
                return out

    def _stable(self, hook_name: str, kind: str) -> dict[str, Callable[..., Any]]:
        while True:
            failed_before = self._failed_count()
            out = self._named(hook_name, kind)
            if self._failed_count() == failed_before:
                return out

    def _collect_provides(self) -> None:
        """Fill each record's ``provides`` (what it registered, by kind)."""
        for rec in self._records.values():
            rec.provides = {}
        kinds = {
            "skills": "omniact_register_skills",
            "drivers": "omniact_register_drivers",
            "monitors": "omniact_register_monitors",
            "memory_backends": "omniact_register_memory_backends",
            "planners": "omniact_register_planners",
            "model_clients": "omniact_register_model_clients",
            "skill_strategies": "omniact_register_skill_strategies",
            "detectors": "omniact_register_detectors",
            "commands": "omniact_register_commands",
            "simulators": "omniact_register_simulators",
            "deployments": "omniact_register_deployments",
        }
        for kind, hook_name in kinds.items():
            def note(owner: str, item: Any, *rest: Any, _kind: str = kind) -> None:
                label = item if isinstance(item, str) else getattr(item, "name", repr(item))
                if _kind == "skill_strategies":
                    label = f"{getattr(item, 'skill', '?')}:{label}"
                rec = self._records.get(owner)
                if rec is not None:
                    rec.provides.setdefault(_kind, []).append(label)

            self._call_register_hook(hook_name, note)


def _check_command(name: str, command: Any) -> None:
    if isinstance(command, str):
        return  # a dotted module path, imported when the parser is built
    missing = [a for a in ("HELP", "add_arguments", "run") if not hasattr(command, a)]
    if missing:
        raise TypeError(f"command {name!r}: missing {', '.join(missing)} (give a module defining HELP, "
                        "add_arguments(parser) and run(args), or its dotted path)")


def _check_simulator(name: str, simulator: Any) -> None:
    missing = [a for a in ("perturbation_kinds", "platforms", "open_world") if not hasattr(simulator, a)]
    if missing:
        raise TypeError(f"simulator {name!r}: missing {', '.join(missing)} (see omniact_sdk.simulation.Simulator)")


def _check_path(name: str, path: Any) -> None:
    if not isinstance(path, (str, Path)):
        raise TypeError(f"deployment {name!r}: give the path of a TOML file, got {type(path).__name__}")


def resolve(ref: Any) -> Any:
    """A registered object, or the object a ``"package.module:Name"`` reference
    names (imported now). Lets plugins register drivers without importing them."""
    if not isinstance(ref, str):
        return ref
    module, sep, attr = ref.partition(":")
    if not sep or not module or not attr:
        raise ValueError(f"a lazy reference looks like 'package.module:Name', got {ref!r}")
    import importlib

    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        from . import __version__

        return __version__


def make_plugin_host(**kwargs: Any) -> PluginHost:
    """Build a :class:`PluginHost`; keyword arguments as for its constructor."""
    return PluginHost(**kwargs)
