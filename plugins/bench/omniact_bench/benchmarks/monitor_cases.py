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
        "preempt": true,                             # also run it live through the executor
        "objects": [["pillbox", "pillbox", "tray"], ...]}  # (name, kind, container); null: the default layout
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

__all__ = ["SEED_RANGES", "Trial", "TrialSet", "generate", "generate_wide", "load_trials"]

#: Object classes the pick-and-place expert handles, with where they start in the default layout.
ITEMS: tuple[tuple[str, str], ...] = (
    ("pillbox", "tray"), ("bottle", "tray"), ("sponge", "tray"), ("cup", "table"), ("book", "table"),
)
TARGETS = ("basket", "tray", "table")
FAILURES = ("remove_object", "slip_after_lift", "displace_before_grasp", "missing_at_start")

#: The "wide" evaluation set adds the achromatic classes (white bowls, a black remote on the table).
WIDE_ITEMS: tuple[tuple[str, str], ...] = ITEMS + (("bowl", "table"), ("remote", "table"))
#: The default layout with the black remote in place of the second bowl (the table holds no more).
REMOTE_LAYOUT: list[tuple[str, str, str]] = [
    ("pillbox", "pillbox", "tray"), ("bottle", "bottle", "tray"), ("sponge", "sponge", "tray"),
    ("bowl_1", "bowl", "table"), ("remote", "remote", "table"), ("cup", "cup", "table"), ("book", "book", "table")]

#: Scene seeds per use, disjoint by construction (``tests`` check it): the built-in sets draw from
#: [0, 10000), the wide evaluation set from [20000, 30000), training and tuning data from [40000, 50000).
SEED_RANGES: dict[str, tuple[int, int]] = {"legacy": (0, 10_000), "wide": (20_000, 30_000),
                                           "train": (40_000, 50_000)}

#: Condition ranges of the wide set (docs/executor.md, "Evaluation sets"). Wider than anything tuning or
#: training saw: the extended set has lighting 0.55-1.35, noise <= 12, slips 0-0.4 s into the carry,
#: pushes of 5-9 cm; the training generator (omniact_sdk.monitors.learned data) stays inside 0.5-1.5,
#: noise <= 14, and its own seed range.
WIDE = {"lighting": (0.35, 1.8), "noise": (0.0, 4.0, 8.0, 12.0, 16.0, 20.0), "slip_delay": (0.0, 1.2),
        "remove_delay": (0.0, 1.2), "displace_m": (0.03, 0.14)}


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
    objects: Optional[list[tuple[str, str, str]]] = Field(
        default=None, description="the scene's (name, kind, container) list; None: the default layout")

    def layout(self) -> Optional[list[tuple[str, str, str]]]:
        """The scene layout for ``SimWorld.tabletop`` (None: the default one)."""
        return None if self.objects is None else [tuple(o) for o in self.objects]  # type: ignore[misc]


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


def _wide_trial(rng: random.Random, tid: str, failure: Optional[str], preempt: bool) -> Trial:
    item, source = rng.choice(WIDE_ITEMS)
    target = rng.choice([t for t in TARGETS if t != source])
    pert: Optional[dict[str, Any]] = None
    if failure == "missing_at_start":
        pert = {"kind": failure, "target": item}
    elif failure == "displace_before_grasp":
        pert = {"kind": failure, "magnitude": round(rng.uniform(*WIDE["displace_m"]), 3)}
    elif failure == "remove_object":
        pert = {"kind": failure, "phase": rng.choice(["lift", "carry", "carry"]),
                "delay": round(rng.uniform(*WIDE["remove_delay"]), 2)}
    elif failure == "slip_after_lift":
        # Anywhere in the carry, late ones included (the object then lands beside the target).
        pert = {"kind": failure, "phase": "carry", "delay": round(rng.uniform(*WIDE["slip_delay"]), 2)}
    lo, hi = SEED_RANGES["wide"]
    return Trial(id=tid, seed=rng.randrange(lo, hi), item=item, source=source, target=target, perturbation=pert,
                 lighting=round(rng.uniform(*WIDE["lighting"]), 2), camera_noise=rng.choice(WIDE["noise"]),
                 preempt=preempt, objects=REMOTE_LAYOUT if item == "remote" else None)


def generate_wide(n: int = 240, *, seed: int = 5, preempt_every: int = 3) -> TrialSet:
    """The second evaluation set: unseen seeds and wider conditions than tuning or training saw,
    every object class including the achromatic ones. Never tune or train on it."""
    rng = random.Random(f"monitor-trials:wide:{seed}")
    trials, seen = [], {}  # type: ignore[var-annotated]
    for i in range(n):
        failure = None if i % 2 == 0 else FAILURES[(i // 2) % len(FAILURES)]
        k = seen[failure] = seen.get(failure, -1) + 1
        preempt = bool(preempt_every) and (
            (failure in ("remove_object", "slip_after_lift") and k % preempt_every == 0)
            or (failure is None and k % (4 * preempt_every) == 0))
        trials.append(_wide_trial(rng, f"wide-{i:03d}", failure, preempt))
    desc = (f"{n} sim pick-and-place trials, evaluation only: {n - n // 2} nominal, {n // 2} perturbed "
            f"({', '.join(FAILURES)}); seeds {SEED_RANGES['wide'][0]}-{SEED_RANGES['wide'][1] - 1}, lighting "
            f"{WIDE['lighting'][0]}-{WIDE['lighting'][1]}, noise up to {max(WIDE['noise']):g}, slips and removals "
            f"0-{WIDE['slip_delay'][1]} s into their phase, pushes {WIDE['displace_m'][0]}-{WIDE['displace_m'][1]} m, "
            f"all classes incl. white bowls and a black remote")
    return TrialSet(name="wide", description=desc, trials=trials)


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
        ("monitor_wide", generate_wide()),
    ]
    paths = []
    for fname, ts in sets:
        p = out / f"{fname}.json"
        p.write_text(json.dumps(ts.model_dump(), indent=1) + "\n", encoding="utf-8")
        paths.append(p)
    return paths
