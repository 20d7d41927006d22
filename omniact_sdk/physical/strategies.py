"""Strategies: *how* a physical skill runs on the devices it was given.

A plugin contributes strategies through ``omniact_register_skill_strategies``;
for each call the skill asks the :class:`StrategyBook` for the one named in
``[settings.skills]`` or else the most recently registered one whose
``accepts`` says it drives these devices (plugins register after the core,
so a plugin's strategy wins over the core's generic one).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Iterable, Mapping, Optional, TypeVar

from ..actions import SkillResult

if TYPE_CHECKING:
    from ..hal import Arm, Camera, Gripper, MobileBase
    from ..plugins import PluginHost
    from ..skills import SkillContext
    from .detection import Detector
    from .get_observation import GetObservationParams
    from .navigate_to import NavigateToParams
    from .pick_and_place import PickAndPlaceParams

__all__ = ["GraspStrategy", "NavigationStrategy", "ObservationStrategy", "SkillStrategy", "StrategyBook",
           "STRATEGY_BOOK"]

S = TypeVar("S", bound="SkillStrategy")

#: The ``ctx.resources`` key the core keeps the deployment's book under (core-private).
STRATEGY_BOOK = "core.physical.strategies"


class SkillStrategy(ABC):
    """Base of every strategy: a unique ``name`` per skill."""

    name: ClassVar[str]
    skill: ClassVar[str]
    #: True: runs only where ``[settings.skills]`` names it, never as the default
    #: (a learned policy needs its checkpoint configured).
    explicit: ClassVar[bool] = False


class GraspStrategy(SkillStrategy):
    """Runs ``pick_and_place`` on an arm and a gripper."""

    skill = "pick_and_place"

    @abstractmethod
    def accepts(self, arm: "Arm", gripper: "Gripper") -> bool:
        """True when this strategy can drive these devices."""

    @abstractmethod
    def pick_and_place(self, arm: "Arm", gripper: "Gripper", params: "PickAndPlaceParams",
                       ctx: "SkillContext") -> SkillResult:
        """Move the item; check ``ctx.cancel`` often, report ``ctx.progress``,
        return a result code for every expected failure."""


class NavigationStrategy(SkillStrategy):
    """Runs ``navigate_to`` on a mobile base."""

    skill = "navigate_to"

    @abstractmethod
    def accepts(self, base: "MobileBase") -> bool: ...

    @abstractmethod
    def navigate(self, base: "MobileBase", params: "NavigateToParams", ctx: "SkillContext") -> SkillResult: ...


class ObservationStrategy(SkillStrategy):
    """Runs ``get_observation`` on cameras."""

    skill = "get_observation"

    @abstractmethod
    def accepts(self, cameras: Mapping[str, "Camera"]) -> bool: ...

    @abstractmethod
    def observe(self, cameras: Mapping[str, "Camera"], params: "GetObservationParams",
                ctx: "SkillContext") -> SkillResult: ...


class StrategyBook:
    """The strategies and detector factories of one deployment, in registration order."""

    def __init__(self, strategies: Iterable[SkillStrategy] = (),
                 detectors: Optional[Mapping[str, Callable[..., Any]]] = None) -> None:
        self._strategies = list(strategies)
        self._detectors = dict(detectors or {})
        self._built: dict[tuple[str, str], "Detector"] = {}

    @classmethod
    def from_host(cls, host: "PluginHost") -> "StrategyBook":
        return cls(host.skill_strategies(), host.detectors())

    def names(self, kind: type[SkillStrategy]) -> list[str]:
        return [s.name for s in self._strategies if isinstance(s, kind)]

    def choose(self, kind: type[S], wanted: str, *devices: Any) -> S:
        """The strategy called ``wanted``, or the last registered one that accepts
        ``devices``. LookupError says what exists."""
        pool = [s for s in reversed(self._strategies) if isinstance(s, kind)]
        if wanted:
            for s in pool:
                if s.name == wanted:
                    if not s.accepts(*devices):  # type: ignore[attr-defined]
                        raise LookupError(f"strategy {wanted!r} cannot drive "
                                          f"{', '.join(type(d).__name__ for d in devices)}")
                    return s
            raise LookupError(f"unknown {kind.skill} strategy {wanted!r}; known: {', '.join(self.names(kind))}")
        for s in pool:
            if not s.explicit and s.accepts(*devices):  # type: ignore[attr-defined]
                return s
        raise LookupError(f"no {kind.skill} strategy drives {', '.join(type(d).__name__ for d in devices)}; "
                          f"known: {', '.join(self.names(kind)) or 'none'}")

    def detector(self, name: str, options: Mapping[str, Any]) -> "Detector":
        """The detector ``name`` built with ``options`` (once per book)."""
        if name not in self._detectors:
            raise LookupError(f"unknown detector {name!r}; known: {', '.join(sorted(self._detectors)) or 'none'}")
        key = (name, repr(sorted(options.items())))
        if key not in self._built:
            from ..plugins import resolve

            self._built[key] = resolve(self._detectors[name])(**options)
        return self._built[key]


def strategy_book(ctx: "SkillContext") -> StrategyBook:
    """The deployment's book: put there by the runtime, or (a bare context in a
    test or script) discovered once from the installed plugins."""

    def discover() -> StrategyBook:
        from ..plugins import PluginHost

        return StrategyBook.from_host(PluginHost())

    return ctx.resource(STRATEGY_BOOK, discover)
