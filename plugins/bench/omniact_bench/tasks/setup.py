"""Turn a task's run into simulator set-up, and read device states back.

The simulator is whichever plugin registers one (``omniact_register_simulators``);
the IoT plugin is imported inside the functions that need it, so loading and
scoring a suite needs neither MuJoCo nor paho.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Optional, Sequence, Union

from .records import norm
from .schema import DeviceFault, InitialConditions, RunSpec, SimPerturbation, Task

if TYPE_CHECKING:
    from omniact_sdk.simulation import SimulatedWorld, Simulator

__all__ = ["RunSetup", "apply_device_states", "find_simulator", "prepare_run", "snapshot_device", "snapshot_devices"]


@dataclass
class RunSetup:
    """Everything a runner needs for run ``index`` of ``task``."""

    task: Task
    index: int
    seed: int
    initial: InitialConditions
    perturbations: list[SimPerturbation] = field(default_factory=list)
    device_faults: list[DeviceFault] = field(default_factory=list)

    @property
    def perturbed(self) -> bool:
        return self.task.runs[self.index].perturbed

    def open_world(self, simulator: Optional["Simulator"] = None, *, key: Optional[str] = None) -> "SimulatedWorld":
        """A fresh simulated world for this run: the task's platform, the run's seed and
        initial conditions, its perturbations armed. Close it (or use ``with``) when done."""
        sim = simulator or find_simulator()
        world = sim.open_world(self.task.platform, seed=self.seed, key=key,
                               initial=self.initial.model_dump(include={"layout", "placements", "absent", "base_start"}))
        try:
            for p in self.perturbations:
                world.schedule(p.model_dump())
        except BaseException:
            world.close()
            raise
        return world

    def devices(self) -> list[Any]:
        """The default simulated smart-home devices with this run's initial states."""
        from omniact_iot_mqtt.simulators import default_devices

        devices = default_devices()
        apply_device_states(devices, self.initial.devices)
        return devices

    def inject_faults(self, home: Any) -> None:
        """Arm the device faults on a started ``SimulatedHome``."""
        for f in self.device_faults:
            home[f.device].inject(f.fault, times=f.times)


def prepare_run(task: Task, index: int) -> RunSetup:
    if not 0 <= index < len(task.runs):
        raise IndexError(f"task {task.id!r} has {len(task.runs)} run(s); run {index} does not exist")
    run: RunSpec = task.runs[index]
    return RunSetup(task=task, index=index, seed=run.seed, initial=task.initial_for(index),
                    perturbations=[i for i in run.inject if isinstance(i, SimPerturbation)],
                    device_faults=[i for i in run.inject if isinstance(i, DeviceFault)])


# -- the simulator --------------------------------------------------------------------------


def find_simulator(name: Optional[str] = None) -> "Simulator":
    """The simulator a plugin registers under ``name``; without a name, the only one."""
    from omniact_sdk.plugins import PluginHost

    found = PluginHost().simulators()
    if name is None and len(found) == 1:
        return next(iter(found.values()))
    if name in found:
        return found[name]
    known = ", ".join(sorted(found)) or "none (install omniact-sim-mujoco or another simulator plugin)"
    what = f"no simulator {name!r}" if name else "several simulators; name one"
    raise LookupError(f"{what}; registered: {known}")


# -- device states ------------------------------------------------------------------------------


def _find(devices: Sequence[Any], name: str) -> Any:
    want = norm(name)
    for d in devices:
        if want in (norm(d.name), norm(getattr(d, "object_id", ""))):
            return d
    words = set(want.split())
    hits = [d for d in devices if words <= set(norm(d.name).split())]
    if len(hits) == 1:
        return hits[0]
    raise KeyError(f"no simulated device {name!r}; have: {', '.join(d.name for d in devices)}")


def snapshot_device(device: Any) -> dict[str, Any]:
    """A simulated device's state in the suite's normalised form (docs/tasks.md)."""
    s = dict(device.state)
    kind = getattr(device, "component", "")
    if kind == "light":
        scale = getattr(device, "scale", 255) or 255
        return {"kind": "light", "state": str(s.get("state", "OFF")).lower(),
                "brightness": round(100 * int(s.get("brightness") or 0) / scale)}
    if kind == "climate":
        mode = str(s.get("mode", "off"))
        return {"kind": "climate", "power": "off" if mode == "off" else "on", "mode": mode,
                "temperature": s.get("temperature"), "fan_mode": s.get("fan_mode"),
                "current_temperature": s.get("current_temperature")}
    if kind == "select":
        return {"kind": "select", "option": s.get("option")}
    if kind == "media_player":
        return {"kind": "media_player", "state": s.get("state"), "audio_type": s.get("audio_type"),
                "track": s.get("track"), "volume": s.get("volume")}
    return {"kind": kind or "unknown", **s}


def snapshot_devices(devices: Union[Iterable[Any], Any]) -> dict[str, dict[str, Any]]:
    """{device name: normalised state} for a ``SimulatedHome`` or a list of simulated devices."""
    items = getattr(devices, "devices", devices)
    return {d.name: snapshot_device(d) for d in items}


def apply_device_states(devices: Sequence[Any], states: Mapping[str, Mapping[str, Any]]) -> None:
    """Set initial states (normalised form) on simulated devices before they connect."""
    for name, wanted in states.items():
        d = _find(devices, name)
        kind = getattr(d, "component", "")
        for attr, value in wanted.items():
            _set(d, kind, attr, value)


def _set(d: Any, kind: str, attr: str, value: Any) -> None:
    where = f"initial device state {d.name}.{attr}"
    if kind == "light" and attr == "state":
        if str(value).lower() not in ("on", "off"):
            raise ValueError(f"{where}: use 'on' or 'off', not {value!r}")
        d.state["state"] = str(value).upper()
    elif kind == "light" and attr == "brightness":
        d.state["brightness"] = round(float(value) * d.scale / 100)
    elif kind == "climate" and attr == "power":
        if str(value).lower() == "off":
            d.state["mode"] = "off"
        elif d.state.get("mode") == "off":
            d.state["mode"] = "cool"
    elif kind == "climate" and attr in ("mode", "temperature", "fan_mode", "current_temperature"):
        d.state[attr] = value
    elif kind == "select" and attr == "option":
        if value not in d.options:
            raise ValueError(f"{where}: {value!r} is not an option; options: {', '.join(d.options)}")
        d.state["option"] = value
    elif kind == "media_player" and attr in ("state", "audio_type", "track", "volume"):
        d.state[attr] = value
    else:
        raise ValueError(f"{where}: not an attribute a {kind or 'device'} takes (docs/tasks.md lists them)")
