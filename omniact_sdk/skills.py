"""Skills: the one action space every planner routes into.

A skill is ``(name, action_type, domain, Params, execute)``. ``Params`` is a
pydantic model (closed: unknown parameters are errors); ``execute`` runs in a
worker thread and receives the validated parameters and a :class:`SkillContext`.
Plugins contribute skills through the ``omniact_register_skills`` hook.
"""

from __future__ import annotations

import difflib
import inspect
import logging
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Iterator, Mapping, Optional, TypeVar, Union

from pydantic import BaseModel, ConfigDict, create_model

from .actions import ActionType, Domain, ResultCode, SkillResult
from .errors import DuplicateNameError, SkillCancelled
from .schema import to_strict_schema

if TYPE_CHECKING:
    from .hal.device import Device

__all__ = [
    "CancelToken",
    "Skill",
    "SkillContext",
    "SkillParams",
    "SkillRegistry",
    "skill",
]

T = TypeVar("T")


class SkillParams(BaseModel):
    """Base for skill parameter models: closed, and strings bounded in size."""

    model_config = ConfigDict(extra="forbid", str_max_length=4096)


class NoParams(SkillParams):
    """For skills that take no parameters (``get_observation({})``)."""


class CancelToken:
    """A thread-safe cancellation flag with the reason it was set."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.reason: str = ""

    def cancel(self, reason: str = "cancelled") -> None:
        if not self._event.is_set():
            self.reason = reason
            self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()

    def wait(self, timeout: float) -> bool:
        """Sleep up to ``timeout`` seconds; True if cancelled meanwhile."""
        return self._event.wait(timeout)

    def raise_if_cancelled(self) -> None:
        if self._event.is_set():
            raise SkillCancelled(self.reason)


ProgressCallback = Callable[[float, str], None]


@dataclass
class SkillContext:
    """What a running skill may use. Built by the executor for each call.

    ``devices`` maps deployment device names to live HAL devices; ``settings``
    is the deployment's whole ``[settings]`` table (each plugin reads and
    validates its own key with :func:`omniact_sdk.config.section`);
    ``resources`` is a cache shared by all skills of one deployment (one MQTT
    client for four devices, the simulator world, output channels).
    """

    devices: Mapping[str, "Device"] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    resources: dict[str, Any] = field(default_factory=dict)
    cancel: CancelToken = field(default_factory=CancelToken)
    on_progress: Optional[ProgressCallback] = None
    deadline: Optional[float] = None  # time.monotonic() value
    logger: logging.Logger = field(default_factory=lambda: logging.getLogger("omniact.skill"))
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def progress(self, fraction: float, note: str = "") -> None:
        if self.on_progress is not None:
            self.on_progress(max(0.0, min(1.0, fraction)), note)

    def device(self, name: str, kind: type[T]) -> T:
        """The device called ``name``, checked to implement ``kind``."""
        try:
            dev = self.devices[name]
        except KeyError:
            known = ", ".join(sorted(self.devices)) or "none"
            raise LookupError(f"no device named {name!r} (known: {known})") from None
        if not isinstance(dev, kind):
            raise TypeError(f"device {name!r} is a {type(dev).__name__}, not a {kind.__name__}")
        return dev

    def devices_of(self, kind: type[T]) -> dict[str, T]:
        return {n: d for n, d in self.devices.items() if isinstance(d, kind)}

    def resource(self, key: str, factory: Callable[[], T]) -> T:
        """A shared object, created once per deployment on first use."""
        with self._lock:
            if key not in self.resources:
                self.resources[key] = factory()
            return self.resources[key]

    def check_may_act(self, what: str = "an action") -> None:
        """Raise ``CallAlreadyReported`` when this call's result was already reported
        (see :mod:`omniact_sdk.call_scope`); call it before each action a skill takes
        by its own means."""
        from .call_scope import check_may_act

        check_may_act(what)

    def remaining(self) -> Optional[float]:
        if self.deadline is None:
            return None
        return max(0.0, self.deadline - time.monotonic())


class Skill(ABC):
    """Base class of every skill.

    Subclasses set the class attributes and implement :meth:`execute`. The
    docstring is the description shown to planners unless ``description`` is set.
    ``sentences`` are intent templates (hassil syntax) for the offline planner;
    ``examples`` are natural requests the skill serves (optionally with fixed
    values after ``|``, as in templates), the exemplars its meaning is
    recognised by when no template matches.
    """

    name: ClassVar[str]
    action_type: ClassVar[ActionType]
    domain: ClassVar[Domain]
    Params: ClassVar[type[BaseModel]] = NoParams
    description: ClassVar[str] = ""
    aliases: ClassVar[tuple[str, ...]] = ()
    sentences: ClassVar[tuple[str, ...]] = ()
    examples: ClassVar[tuple[str, ...]] = ()
    #: True for a skill that only reads (a lookup, an observation), False for one
    #: that changes something; None: inferred (sense actions read).
    informational: ClassVar[Optional[bool]] = None
    #: What a report calls the source of this skill's results ("the weather service");
    #: empty: "the" and the name in words.
    source_label: ClassVar[str] = ""
    #: The world list of the devices a skill drives when it takes no device
    #: parameter ("climate_devices"): naming one of them in a request is about this skill.
    controls: ClassVar[str] = ""
    agent: ClassVar[str] = ""
    #: HAL interfaces (``Arm``, ``Gripper``, ...) the deployment must have a device
    #: of for this skill to be offered; () for skills that need no hardware.
    requires: ClassVar[tuple[type, ...]] = ()
    #: ``"thread"``: runs in a thread of the executor and honours ``ctx.cancel``
    #: (acting only through SDK primitives, or checking ``ctx.check_may_act()``);
    #: ``"process"``: a cyber skill that cannot be cancelled runs in a child
    #: process, killed at its time limit (it gets no shared resources or devices).
    isolation: ClassVar[str] = "thread"

    @abstractmethod
    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        """Run the skill. Never raise for an expected failure: return a code."""

    # -- how planners talk about it ----------------------------------------
    def describe(self, params: Mapping[str, Any]) -> str:
        """A short verb phrase for a call with ``params`` ("go to the entrance"), for
        reports and progress notes. Default: the sentence template that fits the call
        best, filled in; without one, the name and the values."""
        from .phrases import render_call

        phrase = render_call(self.sentences, params)
        if phrase:
            return phrase
        args = ", ".join(str(v) for v in params.values() if v not in (None, "", "none"))
        return self.name.replace("_", " ") + (f" ({args})" if args else "")

    def is_informational(self) -> bool:
        """Whether its results are what the user wants to hear (``informational``; sense actions by default)."""
        if self.informational is not None:
            return bool(self.informational)
        return ActionType(self.action_type) is ActionType.SENSE

    def label(self) -> str:
        return self.source_label or "the " + self.name.replace("_", " ")

    # -- derived ---------------------------------------------------------
    def summary(self) -> str:
        text = self.description or inspect.getdoc(type(self)) or ""
        return text.strip()

    def parameters_schema(self) -> dict[str, Any]:
        return to_strict_schema(self.Params.model_json_schema())

    def tool_schema(self) -> dict[str, Any]:
        """This skill as one entry of the exported action space."""
        return {
            "name": self.name,
            "action_type": ActionType(self.action_type).value,
            "domain": Domain(self.domain).value,
            "description": self.summary(),
            "aliases": list(self.aliases),
            "parameters": self.parameters_schema(),
        }

    def __repr__(self) -> str:
        return f"<Skill {self.name} {ActionType(self.action_type).value}/{Domain(self.domain).value}>"


_SKILL_FIELDS = ("name", "action_type", "domain", "Params")


def _check_skill(obj: Skill) -> None:
    missing = [f for f in _SKILL_FIELDS if not hasattr(obj, f)]
    if missing:
        raise TypeError(f"{type(obj).__name__} is missing skill attributes: {', '.join(missing)}")
    if not isinstance(obj.name, str) or not obj.name.isidentifier():
        raise ValueError(f"skill name {obj.name!r} must be a Python identifier")
    ActionType(obj.action_type)
    Domain(obj.domain)
    if not (isinstance(obj.Params, type) and issubclass(obj.Params, BaseModel)):
        raise TypeError(f"skill {obj.name!r}: Params must be a pydantic model class")


def checked_skill(item: Union[Skill, type[Skill]]) -> Skill:
    """A skill instance (a class is instantiated), checked to have the skill attributes."""
    obj = item() if isinstance(item, type) else item
    _check_skill(obj)
    return obj


class SkillRegistry:
    """Every skill of a deployment, by name and alias."""

    def __init__(self) -> None:
        self._skills: dict[str, Skill] = {}
        self._aliases: dict[str, str] = {}
        self._owner: dict[str, str] = {}

    def register(self, item: Union[Skill, type[Skill]], *, owner: str = "") -> Skill:
        """Add a skill (instance or class). Duplicate names and aliases are errors."""
        obj = checked_skill(item)
        for label in (obj.name, *obj.aliases):
            if label in self._skills or label in self._aliases:
                holder = self._owner.get(self._aliases.get(label, label), "?")
                raise DuplicateNameError(
                    f"skill name {label!r} from {owner or 'caller'} is already registered by {holder}"
                )
        self._skills[obj.name] = obj
        self._owner[obj.name] = owner
        for alias in obj.aliases:
            self._aliases[alias] = obj.name
        return obj

    def get(self, name: str) -> Skill:
        canonical = self._aliases.get(name, name)
        try:
            return self._skills[canonical]
        except KeyError:
            near = self.suggest(name)
            hint = f"; did you mean {', '.join(near)}?" if near else ""
            raise KeyError(f"unknown skill {name!r}{hint}") from None

    def find(self, name: str) -> Optional[Skill]:
        return self._skills.get(self._aliases.get(name, name))

    def owner(self, name: str) -> str:
        return self._owner.get(self._aliases.get(name, name), "")

    def suggest(self, name: str, n: int = 3) -> list[str]:
        labels = list(self._skills) + list(self._aliases)
        return difflib.get_close_matches(str(name)[:128], labels, n=n, cutoff=0.5)

    def names(self) -> list[str]:
        return sorted(self._skills)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self.find(name) is not None

    def __iter__(self) -> Iterator[Skill]:
        return iter(self._skills[n] for n in self.names())

    def __len__(self) -> int:
        return len(self._skills)

    def action_space(self) -> list[dict[str, Any]]:
        """Every skill's strict schema, sorted by name."""
        return [s.tool_schema() for s in self]

    def openai_tools(self) -> list[dict[str, Any]]:
        """The action space in the OpenAI ``tools`` format (function calling)."""
        return [
            {
                "type": "function",
                "function": {
                    "name": s.name,
                    "description": s.summary(),
                    "parameters": s.parameters_schema(),
                    "strict": True,
                },
            }
            for s in self
        ]

    def validate_step(self, raw: Any, **kwargs: Any) -> "ValidatedStep":
        """Parse and check a planner answer; see :func:`omniact_sdk.validation.validate_step`."""
        from .validation import validate_step

        return validate_step(self, raw, **kwargs)


# -- function skills -------------------------------------------------------


class FunctionSkill(Skill):
    """A skill made from a plain function by :func:`skill`."""

    def __init__(self, fn: Callable[..., Any], *, name: str, action_type: ActionType, domain: Domain,
                 params: type[BaseModel], description: str, aliases: tuple[str, ...],
                 sentences: tuple[str, ...], wants_ctx: bool, examples: tuple[str, ...] = ()) -> None:
        self._fn = fn
        self._wants_ctx = wants_ctx
        self.name = name  # type: ignore[misc]
        self.action_type = action_type  # type: ignore[misc]
        self.domain = domain  # type: ignore[misc]
        self.Params = params  # type: ignore[misc]
        self.description = description  # type: ignore[misc]
        self.aliases = aliases  # type: ignore[misc]
        self.sentences = sentences  # type: ignore[misc]
        self.examples = examples  # type: ignore[misc]

    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        kwargs = params.model_dump()
        out = self._fn(ctx, **kwargs) if self._wants_ctx else self._fn(**kwargs)
        if isinstance(out, SkillResult):
            return out
        if out is None:
            return SkillResult.success()
        if isinstance(out, dict):
            return SkillResult(code=ResultCode.OK, data=out)
        return SkillResult(code=ResultCode.OK, message=str(out))


def skill(
    *,
    action_type: Union[ActionType, str],
    domain: Union[Domain, str] = Domain.CYBER,
    name: Optional[str] = None,
    aliases: tuple[str, ...] = (),
    sentences: tuple[str, ...] = (),
    examples: tuple[str, ...] = (),
) -> Callable[[Callable[..., Any]], FunctionSkill]:
    """Turn a typed function into a skill. A first parameter named ``ctx``
    receives the :class:`SkillContext`; the others become ``Params`` fields.

    >>> @skill(action_type="tool")
    ... def current_time(timezone: str = "UTC") -> dict:
    ...     '''Tell the current time in a time zone.'''
    ...     return {"timezone": timezone}
    """

    def wrap(fn: Callable[..., Any]) -> FunctionSkill:
        sig = inspect.signature(fn)
        params = list(sig.parameters.values())
        wants_ctx = bool(params) and params[0].name == "ctx"
        fields: dict[str, Any] = {}
        for p in params[1:] if wants_ctx else params:
            if p.annotation is inspect.Parameter.empty:
                raise TypeError(f"skill {fn.__name__}: parameter {p.name!r} needs a type annotation")
            default = ... if p.default is inspect.Parameter.empty else p.default
            fields[p.name] = (p.annotation, default)
        model = create_model(f"{fn.__name__}_params", __base__=SkillParams, **fields)
        return FunctionSkill(
            fn,
            name=name or fn.__name__,
            action_type=ActionType(action_type),
            domain=Domain(domain),
            params=model,
            description=(inspect.getdoc(fn) or "").strip(),
            aliases=aliases,
            sentences=sentences,
            examples=examples,
            wants_ctx=wants_ctx,
        )

    return wrap


if TYPE_CHECKING:
    from .validation import ValidatedStep
