"""Every hook an omniact plugin can implement. Nothing else lives here.

Plugins are modules or objects found through the ``omniact`` entry-point group
(or registered by hand with :meth:`omniact_sdk.plugins.PluginHost.register`).
Implement a hook with the public marker::

    from omniact_sdk import hookimpl

    @hookimpl
    def omniact_register_skills(register):
        register(PickAndPlace())

Hooks are called by keyword. The ``omniact_register_*`` hooks take a single
``register`` callback, so one plugin may contribute any number of items; the
``firstresult`` hooks (one provider answers, e.g. the monitor calibration)
return a value, and the first non-None one wins. ``register`` raises
:class:`omniact_sdk.errors.DuplicateNameError` when a name is already taken; a
plugin whose hook raises is reported and none of its items from that hook are
kept (in strict mode the error propagates).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional

import pluggy

if TYPE_CHECKING:
    from pathlib import Path

    from .hal.device import Device
    from .physical.strategies import SkillStrategy
    from .runtime import Runtime
    from .simulation import Simulator
    from .skills import Skill
    from .world import WorldNames

_hookspec = pluggy.HookspecMarker("omniact")

#: ``register(skill)``: a :class:`~omniact_sdk.skills.Skill` instance or class.
RegisterSkill = Callable[["Skill"], None]
#: ``register(name, device_class)``: a :class:`~omniact_sdk.hal.device.Device` subclass
#: or a ``"package.module:Class"`` reference to one.
RegisterDriver = Callable[[str, "type[Device] | str"], None]
#: ``register(name, factory)``: ``factory(**options)`` builds the component.
RegisterFactory = Callable[[str, Callable[..., Any]], None]
#: ``register(strategy)``: a :class:`~omniact_sdk.physical.strategies.SkillStrategy` instance.
RegisterStrategy = Callable[["SkillStrategy"], None]
#: ``register(name, command)``: ``command`` is a module (or an object, or a dotted
#: module path) with ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``.
RegisterCommand = Callable[[str, Any], None]
#: ``register(name, simulator)``: a :class:`~omniact_sdk.simulation.Simulator`.
RegisterSimulator = Callable[[str, "Simulator"], None]
#: ``register(name, path)``: a deployment file that ``--config NAME`` selects.
RegisterDeployment = Callable[[str, "Path | str"], None]


# -- action space ------------------------------------------------------------


@_hookspec
def omniact_register_skills(register: RegisterSkill) -> None:
    """Contribute skills to the action space.

    :param register: call ``register(skill)`` once per skill; ``skill`` is a
        :class:`~omniact_sdk.skills.Skill` subclass or instance. Its ``name``
        and ``aliases`` must be unique across all plugins.

    Since 0.1.
    """


@_hookspec
def omniact_register_skill_strategies(register: RegisterStrategy) -> None:
    """Contribute strategies that run the physical skills on given devices.

    :param register: call ``register(strategy)`` with an instance of a
        :class:`~omniact_sdk.physical.strategies.GraspStrategy` (runs
        ``pick_and_place`` on an Arm + Gripper),
        :class:`~omniact_sdk.physical.strategies.NavigationStrategy`
        (``navigate_to`` on a MobileBase) or
        :class:`~omniact_sdk.physical.strategies.ObservationStrategy`
        (``get_observation`` on Cameras). Names are unique per skill. For each
        call the skill uses the strategy named in ``[settings.skills]``, else
        the last registered one whose ``accepts(devices)`` is true: a plugin's
        strategy wins over the core's generic one.

    Since 0.2.
    """


@_hookspec
def omniact_register_detectors(register: RegisterFactory) -> None:
    """Contribute object detectors for the camera-based strategies.

    :param register: call ``register(name, factory)``; ``factory(**options)``
        (or a ``"package.module:Name"`` reference to it) returns a
        :class:`~omniact_sdk.physical.detection.Detector`. A deployment picks
        one with ``[settings.skills] detector`` and ``detector_options``
        (``color`` is built in).

    Since 0.2.
    """


# -- hardware abstraction layer ---------------------------------------------


@_hookspec
def omniact_register_drivers(register: RegisterDriver) -> None:
    """Contribute HAL drivers that a deployment file can name.

    :param register: call ``register(name, device_class)``; ``name`` is what a
        deployment writes as ``driver = "..."`` (convention:
        ``<plugin>.<kind>``, e.g. ``sim_mujoco.arm``) and ``device_class`` is a
        subclass of :class:`~omniact_sdk.hal.device.Device` (usually of
        ``Arm``, ``Gripper``, ``MobileBase`` or ``Camera``) whose ``Config``
        validates the device's settings, or a ``"package.module:Class"``
        reference to one, imported only when a deployment uses the driver
        (keeps plugin discovery cheap).

    Since 0.1.
    """


@_hookspec
def omniact_register_simulators(register: RegisterSimulator) -> None:
    """Contribute a simulator that task suites and benchmarks can run on.

    :param register: call ``register(name, simulator)``; ``simulator``
        implements :class:`omniact_sdk.simulation.Simulator` (fresh seeded
        worlds per platform, its perturbation kinds, the ground-truth oracle).

    Since 0.2.
    """


# -- execution ---------------------------------------------------------------


@_hookspec
def omniact_register_monitors(register: RegisterFactory) -> None:
    """Contribute visual monitors (fast pixel tier, VLM tier, cascades).

    :param register: call ``register(name, factory)``; ``factory(**options)``
        returns an object implementing :class:`omniact_sdk.monitors.Monitor`.

    Since 0.1.
    """


@_hookspec(firstresult=True)
def omniact_monitor_calibration(runtime: Runtime) -> Optional[Mapping[str, Any]]:
    """The scene calibration of a started deployment's cameras (regions per
    camera, object colours; the shape of
    :class:`omniact_sdk.monitors.calibration.SceneCalibration`), for any monitor
    whose factory takes a ``calibration`` keyword. The first non-None result
    wins; a deployment's own ``[monitor] options.calibration`` overrides it.

    :param runtime: the started :class:`~omniact_sdk.runtime.Runtime` (its devices are active).

    Since 0.2.
    """


# -- memory ------------------------------------------------------------------


@_hookspec
def omniact_register_memory_backends(register: RegisterFactory) -> None:
    """Contribute persistent memory stores.

    :param register: call ``register(name, factory)``; ``factory(**options)``
        returns an object implementing :class:`omniact_sdk.memory.MemoryStore`
        (``sqlite`` and ``memory`` are built in).

    Since 0.1.
    """


# -- planning ----------------------------------------------------------------


@_hookspec
def omniact_register_planners(register: RegisterFactory) -> None:
    """Contribute planners (LLM, offline intent, scripted, ...).

    :param register: call ``register(name, factory)``; ``factory(**options)``
        returns an object implementing :class:`omniact_sdk.planners.Planner`.

    Since 0.1.
    """


@_hookspec
def omniact_register_model_clients(register: RegisterFactory) -> None:
    """Contribute model clients (chat, vision, embeddings) that planners,
    monitors and memory compressors can be configured to use.

    :param register: call ``register(name, factory)``; ``factory(**options)``
        returns a client object (see :mod:`omniact_sdk.models`).

    Since 0.1.
    """


# -- command line and named deployments --------------------------------------


@_hookspec
def omniact_register_commands(register: RegisterCommand) -> None:
    """Contribute subcommands to the ``omniact`` command line.

    :param register: call ``register(name, command)``; ``command`` is a module,
        an object, or a dotted path to a module, defining ``HELP`` (one line),
        ``add_arguments(parser)`` (an :class:`argparse.ArgumentParser`) and
        ``run(args) -> int``. A name the core already uses is an error; keep the
        module's top-level imports light, it is imported whenever the parser is built.

    Since 0.2.
    """


@_hookspec
def omniact_register_deployments(register: RegisterDeployment) -> None:
    """Contribute named deployment files, selected with ``--config NAME``.

    :param register: call ``register(name, path)``; ``path`` is a TOML
        deployment file (usually shipped as package data).

    Since 0.2.
    """


# -- deployment lifecycle ----------------------------------------------------


@_hookspec
def omniact_runtime_started(runtime: Runtime) -> None:
    """Called once when a deployment has started: its devices are active and
    ``runtime.settings`` / ``runtime.resources`` are in place, before the first
    request. Start what your settings ask for (simulated devices, an embedded
    broker) and register clean-up with ``runtime.on_close(callback)``; names
    for planners go through :func:`omniact_world_names`. An exception aborts
    the start.

    :param runtime: the :class:`~omniact_sdk.runtime.Runtime` being started.

    Since 0.1.
    """


@_hookspec
def omniact_world_names(runtime: Runtime) -> Optional[WorldNames]:
    """The names this plugin knows in a started deployment (its scenes' objects
    and places, the devices it discovered), for planner grounding. Every
    plugin's answer is combined in registration order without verbatim
    duplicates; ``[settings.world]`` replaces a key at the end. Called whenever
    a planner needs the names (each request), so it may reflect what was
    discovered since the start.

    :param runtime: the started :class:`~omniact_sdk.runtime.Runtime`.
    :returns: a :class:`~omniact_sdk.world.WorldNames` (or a ``{key: [names]}``
        mapping), or None when it knows none.

    Since 0.2.
    """


@_hookspec
def omniact_runtime_stopping(runtime: Runtime) -> None:
    """Called once when a deployment stops, before its ``on_close`` callbacks
    run and its devices shut down. Errors are logged, never raised.

    :param runtime: the :class:`~omniact_sdk.runtime.Runtime` being stopped.

    Since 0.1.
    """
