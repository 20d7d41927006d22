"""Scripted-expert demonstrations in the MuJoCo tabletop, written as a
``LeRobotDataset`` with lerobot's own API (``create``, ``add_frame``,
``save_episode``, ``finalize``).

Each episode is a seeded layout (``seed0 + i``), optionally with a visual
perturbation (camera noise, dimmed light). The expert runs through the HAL
devices; every ``1/fps`` simulated seconds the recorder reads the same HAL
observation the ``lerobot`` strategy reads at run time (joints, gripper width,
camera frames), and the action of a frame is the next frame's joints plus the
gripper width commanded by then. Episodes the oracle does not score as
successes are dropped (counted in the summary).
"""

from __future__ import annotations

import random
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional

from pydantic import BaseModel, ConfigDict, Field

from .layout import GRIPPER_KEY, Layout

if TYPE_CHECKING:
    import numpy as np

    from omniact_sdk.hal import Arm, Camera, Gripper

__all__ = ["RecordConfig", "RecordSummary", "observe", "record_dataset", "task_text"]


class RecordConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    episodes: int = Field(default=50, ge=1, description="successful episodes wanted")
    seed0: int = Field(default=1000, description="layout seed of the first attempt")
    max_attempts: Optional[int] = Field(default=None, ge=1, description="give up after this many (default 2x episodes)")
    item: str = "cup"
    source: str = "table"
    target: str = "basket"
    fps: int = Field(default=10, ge=1, le=100)
    cameras: tuple[str, ...] = ("front", "wrist")
    height: int = Field(default=64, ge=16, le=480)
    width: int = Field(default=80, ge=16, le=640)
    visual_perturbation_rate: float = Field(default=0.3, ge=0, le=1,
                                            description="share of episodes with camera noise or dimmed light")
    repo_id: str = "omniact/sim_pick_place"


@dataclass
class RecordSummary:
    root: str
    episodes: int = 0
    frames: int = 0
    attempts: int = 0
    rejected: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0


def task_text(item: str, target: str) -> str:
    """The language instruction stored with every frame."""
    prep = "in" if target in ("basket",) else "on"
    return f"put the {item} {prep} the {target}"


def observe(layout: Layout, arm: "Arm", gripper: "Gripper", cameras: dict[str, "Camera"]) -> dict[str, Any]:
    """One HAL observation as a LeRobot flat dict (what recorder, strategy and Robot adapter share)."""
    obs: dict[str, Any] = layout.state_dict(arm.get_state().joints, gripper.get_state().width)
    frames = {name: cam.read().image for name, cam in cameras.items()}
    obs.update({name: img for name, img in frames.items() if name in layout.cameras})
    item, detect_cams = layout.detect
    if item:
        from .features import detect

        obs.update(detect(item, {c: frames[c] for c in detect_cams}))
    return obs


def _visual_perturbation(rng: random.Random, rate: float) -> list[Any]:
    from omniact_sim_mujoco.perturb import Perturbation

    if rng.random() >= rate:
        return []
    if rng.random() < 0.5:
        return [Perturbation(kind="camera_noise", magnitude=rng.uniform(4.0, 12.0))]
    return [Perturbation(kind="lighting_change", magnitude=rng.uniform(0.55, 0.85))]


class _Sampler:
    """Reads an observation every ``every`` world ticks while the expert runs
    (wraps the world's ``tick``; rendering happens after the tick, outside the lock)."""

    def __init__(self, world: Any, every: int, read: Callable[[], dict[str, Any]],
                 command: Callable[[], float]) -> None:
        self.world, self.every, self.read, self.command = world, every, read, command
        self.frames: list[dict[str, Any]] = []
        self.commands: list[float] = []
        self._tick = world.tick
        self._n = 0

    def __enter__(self) -> "_Sampler":
        self.sample()
        self.world.tick = self._wrapped
        return self

    def __exit__(self, *exc: object) -> None:
        self.world.tick = self._tick

    def sample(self) -> None:
        self.frames.append(self.read())
        self.commands.append(self.command())

    def _wrapped(self) -> None:
        self._tick()
        self._n += 1
        if self._n % self.every == 0:
            self.sample()


def _frames_with_actions(layout: Layout, frames: list[dict[str, Any]], commands: list[float],
                         task: str) -> list[dict[str, Any]]:
    """Frame k's action: frame k+1's joints and the gripper command as of k+1 (the last holds still)."""
    import numpy as np

    out = []
    for k, obs in enumerate(frames):
        nxt = frames[min(k + 1, len(frames) - 1)]
        cmd = commands[min(k + 1, len(commands) - 1)]
        action = [nxt[f"{j}.pos"] for j in layout.joints] + [cmd]
        state = [obs[f"{j}.pos"] for j in layout.joints] + [obs[GRIPPER_KEY]]
        frame: dict[str, Any] = {"observation.state": np.asarray(state, np.float32),
                                 "action": np.asarray(action, np.float32), "task": task}
        for cam in layout.cameras:
            frame[f"observation.images.{cam}"] = obs[cam]
        out.append(frame)
    return out


def run_expert_episode(seed: int, cfg: RecordConfig, perturbations: list[Any]) -> tuple[bool, list[dict[str, Any]], str]:
    """One expert episode on a fresh seeded world: (oracle success, frames with actions, why it failed)."""
    from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper
    from omniact_sim_mujoco.expert import PickAndPlaceRun, resolve_item
    from omniact_sim_mujoco.world import SimWorld

    world = SimWorld.tabletop(seed)
    arm, gripper = SimArm(world=world, name="arm"), SimGripper(world=world, name="gripper")
    cams = {c: SimCamera(SimCameraConfig(camera=c, width=cfg.width, height=cfg.height), world=world, name=c)
            for c in cfg.cameras}
    devices = [arm, gripper, *cams.values()]
    layout = Layout(arm.joint_names, {c: (cfg.height, cfg.width) for c in cfg.cameras})
    try:
        for d in devices:
            d.configure()
            d.activate()
        for p in perturbations:
            world.perturbations.schedule(p)
        every = max(1, round(1.0 / (cfg.fps * world.control_dt)))
        # The command the expert last gave the fingers (0 = close): what a teleoperator's gripper trigger records.
        command = lambda: max(0.0, float(world.gripper.ctl.target))  # noqa: E731
        with _Sampler(world, every, lambda: observe(layout, arm, gripper, cams), command) as sampler:
            result = PickAndPlaceRun(world, arm, gripper, cfg.item, cfg.source, cfg.target).run()
            world.run_for(0.5)  # a short still tail: the policy learns to stop
        world.settle(0.3)
        obj = resolve_item(world, cfg.item, cfg.source) or cfg.item
        where = world.oracle().location(obj) if obj in world.object_names() else "missing"
        ok = result.ok and where == cfg.target
        why = "" if ok else f"result {result.code.value}: {result.message}; oracle: {obj} in {where}"
        return ok, _frames_with_actions(layout, sampler.frames, sampler.commands, task_text(cfg.item, cfg.target)), why
    finally:
        for d in devices:
            d.shutdown()
        world.close()


def record_dataset(out: str | Path, cfg: RecordConfig, *, overwrite: bool = False,
                   progress: Optional[Callable[[int, int], None]] = None) -> RecordSummary:
    """Record ``cfg.episodes`` oracle-successful expert episodes into a new LeRobotDataset at ``out``."""
    from ._compat import require_lerobot

    require_lerobot()
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from omniact_sim_mujoco.mjcf_ur5e import JOINTS

    root = Path(out)
    if root.exists():
        if not overwrite:
            raise FileExistsError(f"{root} exists; pass overwrite=True (--overwrite) to replace it")
        shutil.rmtree(root)
    layout = Layout(JOINTS, {c: (cfg.height, cfg.width) for c in cfg.cameras})
    ds = LeRobotDataset.create(repo_id=cfg.repo_id, fps=cfg.fps, features=layout.dataset_features(), root=root,
                               robot_type="omniact_sim_ur5e", use_videos=False, image_writer_threads=0)
    summary = RecordSummary(root=str(root))
    t0 = time.perf_counter()
    limit = cfg.max_attempts or 2 * cfg.episodes
    rng = random.Random(cfg.seed0)
    while summary.episodes < cfg.episodes and summary.attempts < limit:
        seed = cfg.seed0 + summary.attempts
        summary.attempts += 1
        perturbations = _visual_perturbation(rng, cfg.visual_perturbation_rate)
        ok, frames, why = run_expert_episode(seed, cfg, perturbations)
        if not ok:
            summary.rejected.append({"seed": seed, "why": why})
            continue
        for frame in frames:
            ds.add_frame(frame)
        ds.save_episode()
        summary.episodes += 1
        summary.frames += len(frames)
        if progress is not None:
            progress(summary.episodes, cfg.episodes)
    ds.finalize()
    summary.wall_s = round(time.perf_counter() - t0, 1)
    return summary
