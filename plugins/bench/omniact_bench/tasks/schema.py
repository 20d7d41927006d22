"""The task-suite file format as pydantic models (closed: a misspelt key is an
error that names it). A suite is data: ``docs/tasks.md`` documents every field,
so a new suite runs without code changes (``--suite FILE``).

Predicates are tagged by ``type``. They read recorded data only: the oracle's
world state, device states, the calls the executor answered and what the robot
said; never the plan.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

__all__ = [
    "CallMade", "DeviceFault", "DeviceState", "GripperEmpty", "InitialConditions", "ObjectAt", "BaseAt",
    "Predicate", "RunSpec", "SimPerturbation", "SpokenFact", "SpokenMentions", "SpokenPresence", "SubTask",
    "Suite", "Task", "WorldNames",
]

Platform = Literal["manipulation", "navigation"]
Level = Literal["L1", "L2", "L3"]
Scalar = Union[bool, int, float, str, None]


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# -- predicates over the oracle's world state ------------------------------------------


class ObjectAt(_Closed):
    """``object`` (an instance name, or a class name meaning every instance of
    that class: "bowl") is in/on one of ``at`` (containers, furniture, or the
    oracle's words ``held``, ``floor``, ``removed``). ``negate``: is in none of them."""

    type: Literal["object_at"]
    object: str = Field(min_length=1)
    at: list[str] = Field(min_length=1)
    negate: bool = False

    @field_validator("at", mode="before")
    @classmethod
    def _one_or_many(cls, v: Any) -> Any:
        return [v] if isinstance(v, str) else v


class GripperEmpty(_Closed):
    """The gripper holds nothing at the end (nothing left dangling)."""

    type: Literal["gripper_empty"]


class BaseAt(_Closed):
    """The wheeled base is at ``place`` at the end; with ``ever`` at any recorded
    moment (oracle snapshots after each step, then the final state)."""

    type: Literal["base_at"]
    place: str = Field(min_length=1)
    ever: bool = False


# -- device states ------------------------------------------------------------------------

Op = Literal["eq", "ne", "ge", "gt", "le", "lt", "in"]


class DeviceState(_Closed):
    """One attribute of a device's state compared with ``value``. Attributes are
    those of the normalised snapshot (docs/tasks.md): lights ``state`` (on/off)
    and ``brightness`` (%), the air conditioner ``power``, ``mode``,
    ``temperature``, ``fan_mode``, selects ``option``, the audio player
    ``state``, ``audio_type``, ``track``, ``volume``."""

    type: Literal["device"]
    device: str = Field(min_length=1)
    attribute: str = Field(min_length=1)
    op: Op = "eq"
    value: Union[Scalar, list[Scalar]]

    @model_validator(mode="after")
    def _in_needs_list(self) -> "DeviceState":
        if (self.op == "in") != isinstance(self.value, list):
            raise ValueError("op 'in' takes a list value; the other ops take one value")
        return self


# -- calls the executor answered ----------------------------------------------------------------


class CallMade(_Closed):
    """A call of ``skill`` (name or alias) was answered with ``code``; ``params``
    and ``data`` must match the call's parameters / the result's data: strings
    match when the expected text is contained in the actual one (case, ``_``
    and ``-`` ignored), numbers by value, a list means any of its values."""

    type: Literal["call"]
    skill: str = Field(min_length=1)
    code: str = "OK"
    params: dict[str, Any] = Field(default_factory=dict)
    data: dict[str, Any] = Field(default_factory=dict)
    min_count: int = Field(default=1, ge=1)


# -- the spoken report ---------------------------------------------------------------------------


class SpokenPresence(_Closed):
    """What was said about ``object`` must be true in the world: it is in one
    of ``at`` (oracle) exactly when the report says it is there. The object is
    recognised by its name, class or ``aliases``; a sentence about it with a
    negation ("not", "missing", ...) claims it is absent."""

    type: Literal["spoken_presence"]
    object: str = Field(min_length=1)
    at: list[str] = Field(min_length=1)
    aliases: list[str] = Field(default_factory=list)

    @field_validator("at", mode="before")
    @classmethod
    def _one_or_many(cls, v: Any) -> Any:
        return [v] if isinstance(v, str) else v


class SpokenFact(_Closed):
    """The report repeats a fact a tool returned (the latest OK call of
    ``skill``): a boolean ``field`` with the right polarity in a sentence that
    contains one of ``topic`` (e.g. will_rain, topic rain/snow/umbrella), any
    other value by mentioning it."""

    type: Literal["spoken_fact"]
    skill: str = Field(min_length=1)
    field: str = Field(min_length=1)
    topic: list[str] = Field(default_factory=list)


class SpokenMentions(_Closed):
    """The report mentions all of ``all`` and at least one of ``any`` (when given)."""

    type: Literal["spoken_mentions"]
    all: list[str] = Field(default_factory=list)
    any: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _something(self) -> "SpokenMentions":
        if not self.all and not self.any:
            raise ValueError("spoken_mentions needs 'all' or 'any' words")
        return self


Predicate = Annotated[
    Union[ObjectAt, GripperEmpty, BaseAt, DeviceState, CallMade, SpokenPresence, SpokenFact, SpokenMentions],
    Field(discriminator="type"),
]


class SubTask(_Closed):
    """One step of the task a person would tick off; done when every check holds."""

    name: str = Field(min_length=1)
    check: list[Predicate] = Field(min_length=1)


# -- initial conditions and perturbations -------------------------------------------------------

class SimPerturbation(_Closed):
    """A simulator perturbation. ``kind`` is one of the simulator's own
    (``Simulator.perturbation_kinds``): checked when a run arms it, since the
    suite is data and the simulator a plugin."""

    kind: str = Field(min_length=1, pattern=r"^[a-z_]+$")
    target: str = ""
    phase: Optional[str] = None
    skill: str = ""
    at_time: Optional[float] = Field(default=None, ge=0)
    delay: float = Field(default=0.0, ge=0)
    magnitude: Optional[float] = None
    use_default_phase: bool = True

    @field_validator("kind")
    @classmethod
    def _not_a_device_fault(cls, v: str) -> str:
        if v == "device_fault":
            raise ValueError("device_fault takes device, fault and times (a DeviceFault)")
        return v


class DeviceFault(_Closed):
    """A smart-home device misbehaves for its next ``times`` commands: ``ignore``
    (no echo: TIMEOUT) or ``corrupt`` (echoes another state: MISMATCH)."""

    kind: Literal["device_fault"]
    device: str = Field(min_length=1)
    fault: Literal["ignore", "corrupt"]
    times: int = Field(default=1, ge=1)


# Not a discriminated union: the simulator's kinds are open. extra="forbid" keeps the two apart.
Injection = Union[DeviceFault, SimPerturbation]


class InitialConditions(_Closed):
    """How a run starts. ``layout``: tabletop objects as [name, class, container]
    (default: the simulator's layout); ``placements``: home objects moved onto
    other furniture {object: furniture}; ``absent``: objects taken out of the
    scene before the run; ``base_start``: the home place the base starts at;
    ``devices``: device states {device: {attribute: value}} (normalised form)."""

    layout: Optional[list[tuple[str, str, str]]] = None
    placements: dict[str, str] = Field(default_factory=dict)
    absent: list[str] = Field(default_factory=list)
    base_start: Optional[str] = None
    devices: dict[str, dict[str, Scalar]] = Field(default_factory=dict)

    def merged(self, other: "InitialConditions") -> "InitialConditions":
        """``other`` on top of self: set fields replace, device states merge per attribute."""
        devices = {k: dict(v) for k, v in self.devices.items()}
        for name, state in other.devices.items():
            devices.setdefault(name, {}).update(state)
        return InitialConditions(
            layout=other.layout if other.layout is not None else self.layout,
            placements={**self.placements, **other.placements},
            absent=sorted(set(self.absent) | set(other.absent)),
            base_start=other.base_start or self.base_start,
            devices=devices)


class RunSpec(_Closed):
    """One of a task's runs: scene seed, initial-condition overrides, injections."""

    seed: int = 0
    initial: InitialConditions = Field(default_factory=InitialConditions)
    inject: list[Injection] = Field(default_factory=list)
    note: str = ""

    @property
    def perturbed(self) -> bool:
        return bool(self.inject) or bool(self.initial.absent)


class Task(_Closed):
    id: str = Field(pattern=r"^[a-z0-9][a-z0-9_.-]*$")
    platform: Platform
    level: Level
    request: str = Field(min_length=1)
    origin: str = Field(default="", description="'paper' for the paper's Table task-examples")
    speech_input: bool = Field(default=False, description="the request is meant to be spoken (runners may "
                                                          "synthesise it and pass it through ASR)")
    initial: InitialConditions = Field(default_factory=InitialConditions)
    subtasks: list[SubTask] = Field(min_length=1)
    success: list[Predicate] = Field(default_factory=list, description="extra end conditions (e2e only)")
    ordered: bool = Field(default=True, description="sub-task evidence from calls must come in order")
    runs: list[RunSpec] = Field(min_length=1)

    @property
    def predicates(self) -> list[Any]:
        return [p for s in self.subtasks for p in s.check] + list(self.success)

    def initial_for(self, run: int) -> InitialConditions:
        return self.initial.merged(self.runs[run].initial)


class WorldNames(_Closed):
    """Names the deployment knows (``[settings.world]`` form: ``"name|alias"``)."""

    devices: list[str] = Field(default_factory=list)
    places: list[str] = Field(default_factory=list)
    objects: list[str] = Field(default_factory=list)
    containers: list[str] = Field(default_factory=list)


class Suite(_Closed):
    name: str = Field(min_length=1)
    version: int = 1
    description: str = ""
    world: Optional[WorldNames] = None
    tasks: list[Task] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_ids(self) -> "Suite":
        seen: set[str] = set()
        for t in self.tasks:
            if t.id in seen:
                raise ValueError(f"duplicate task id {t.id!r}")
            seen.add(t.id)
        return self

    def task(self, task_id: str) -> Task:
        for t in self.tasks:
            if t.id == task_id:
                return t
        raise KeyError(f"no task {task_id!r} in suite {self.name!r}; tasks: {', '.join(t.id for t in self.tasks)}")

    def counts(self) -> dict[str, dict[str, int]]:
        """{platform: {level: n}}."""
        out: dict[str, dict[str, int]] = {}
        for t in self.tasks:
            out.setdefault(t.platform, {}).setdefault(t.level, 0)
            out[t.platform][t.level] += 1
        return out
