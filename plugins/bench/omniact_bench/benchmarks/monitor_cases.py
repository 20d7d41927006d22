"""Trial files of the monitor benchmark: data, not code.

A trial file is JSON::

    {"name": "balanced-20",
     "description": "...",
     "cameras": ["front", "side", "wrist"], "width": 320, "height": 240,
     "trials": [
       {"id": "t001", "seed": 11, "item": "pillbox", "source": "tray", "target": "basket",
        "perturbation": {"kind": "remove_object"},   # or null; any sim_mujoco Perturbation fields
        "lighting": 0.8,                             # light scale at the start (1.0 = as built)
        "camera_noise": 6.0,                         # Gaussian pixel noise sigma on every camera
        "preempt": true}                             # also run it live through the executor
     ]}

Labels are not stored: each trial is run in the simulator and labelled by the
evaluation oracle (positive = the object ends in ``target``, the paper's
"expected post-action state achieved"). :func:`generate` writes the built-in
sets deterministically.
"""

from __future__ import annotations

import json
import random
from pathlib import Path
from typing import Any, Optional, Union

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Trial", "TrialSet", "generate", "load_trials"]

#: Object classes the pick-and-place expert handles, with where they start in the default layout.
ITEMS: tuple[tuple[str, str], ...] = (
    ("pillbox", "tray"), ("bottle", "tray"), ("sponge", "tray"), ("cup", "table"), ("book", "table"),
)
TARGETS = ("basket", "tray", "table")
FAILURES = ("remove_object", "slip_after_lift", "displace_before_grasp", "missing_at_start")


class Trial(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: str
    seed: int = 0
    item: str
    source: str
    target: str
    perturbation: Optional[dict[str, Any]] = None
    lighting: float = Field(default=1.0, gt=0, le=3)
    camera_noise: float = Field(default=0.0, ge=0, le=60)
    preempt: bool = False


class TrialSet(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str
    description: str = ""
    cameras: list[str] = Field(default_factory=lambda: ["front", "side", "wrist"])
    width: int = 320
    height: int = 240
    trials: list[Trial]


def load_trials(path: Union[str, Path]) -> TrialSet:
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SystemExit(f"cannot read the trial file {p}: {exc}") from None
    except ValueError as exc:
        raise SystemExit(f"{p} is not JSON: {exc}") from None
    return TrialSet.model_validate(data)


def _trial(rng: random.Random, tid: str, failure: Optional[str], varied: bool, preempt: bool) -> Trial:
    item, source = rng.choice(ITEMS)
    target = rng.choice([t for t in TARGETS if t != source])
    pert: Optional[dict[str, Any]] = None
    if failure == "missing_at_start":
        pert = {"kind": failure, "target": item}
    elif failure == "displace_before_grasp":
        pert = {"kind": failure, "magnitude": round(rng.uniform(0.05, 0.09), 3)}
    elif failure == "remove_object":
        pert = {"kind": failure, "phase": rng.choice(["lift", "carry", "carry"]), "delay": round(rng.uniform(0.0, 0.6), 2)}
    elif failure == "slip_after_lift":
        pert = {"kind": failure, "phase": "carry", "delay": round(rng.uniform(0.0, 0.4), 2)}
    lighting = round(rng.uniform(0.55, 1.35), 2) if varied else 1.0
    noise = rng.choice([0.0, 0.0, 4.0, 8.0, 12.0]) if varied else 0.0
    return Trial(id=tid, seed=rng.randrange(10_000), item=item, source=source, target=target, perturbation=pert,
                 lighting=lighting, camera_noise=noise, preempt=preempt)


def generate(name: str, n: int, *, seed: int, varied: bool, preempt_every: int = 0) -> TrialSet:
    """Half nominal runs, half perturbed ones spread over the failure kinds.
    Nominal runs that fail on their own become the natural failures."""
    rng = random.Random(f"monitor-trials:{name}:{seed}")
    trials = []
    seen: dict[Optional[str], int] = {}
    for i in range(n):
        failure = None if i % 2 == 0 else FAILURES[(i // 2) % len(FAILURES)]
        k = seen[failure] = seen.get(failure, -1) + 1
        # Live runs: the failures a monitor must preempt, and some nominal runs to count false preemptions.
        preempt = bool(preempt_every) and (
            (failure in ("remove_object", "slip_after_lift") and k % preempt_every == 0)
            or (failure is None and k % (5 * preempt_every) == 0))
        trials.append(_trial(rng, f"{name}-{i:03d}", failure, varied, preempt))
    desc = (f"{n} sim pick-and-place trials: {n - n // 2} nominal, {n // 2} perturbed "
            f"({', '.join(FAILURES)}){'; varied seeds, object classes, lighting and camera noise' if varied else ''}")
    return TrialSet(name=name, description=desc, trials=trials)


def write_builtin(folder: Union[str, Path]) -> list[Path]:
    """(Re)write the built-in trial files into ``folder``."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    sets = [
        ("monitor_balanced20", generate("balanced20", 20, seed=1, varied=False, preempt_every=1)),
        ("monitor_extended", generate("extended", 240, seed=2, varied=True, preempt_every=2)),
        ("monitor_quick", generate("quick", 8, seed=3, varied=True, preempt_every=1)),
    ]
    paths = []
    for fname, ts in sets:
        p = out / f"{fname}.json"
        p.write_text(json.dumps(ts.model_dump(), indent=1) + "\n", encoding="utf-8")
        paths.append(p)
    return paths
