"""Train a small ACT policy on a LeRobotDataset on the CPU, with lerobot's
pieces: ``ACTConfig``, ``make_policy`` (features and shapes from the dataset
metadata), ``make_pre_post_processors`` (normalisation from the dataset
stats), the dataset's ``delta_timestamps`` for the action chunk, and
``save_pretrained`` for the policy and both processors, so a checkpoint folder
loads back with ``ACTPolicy.from_pretrained`` and
``PolicyProcessorPipeline.from_pretrained`` like any LeRobot checkpoint.

No pretrained backbone (no weights can be downloaded): the ResNet-18 learns
from scratch, so the learning rates are those of training from zero, not
LeRobot's fine-tuning defaults.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["TrainConfig", "TrainSummary", "train_policy"]


class TrainConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    steps: int = Field(default=2000, ge=1)
    batch_size: int = Field(default=16, ge=1)
    lr: float = Field(default=1e-4, gt=0)
    # One thread: on a loaded 2-core machine two intra-op threads made a step 5x slower, not faster.
    threads: int = Field(default=1, ge=1, description="torch CPU threads")
    workers: int = Field(default=1, ge=0, description="data-loading processes (PNG decoding)")
    seed: int = 0
    chunk_size: int = Field(default=10, ge=1, description="actions predicted per inference (ticks)")
    n_action_steps: int = Field(default=5, ge=1, description="actions executed before the next inference")
    dim_model: int = Field(default=128, ge=16)
    n_heads: int = Field(default=4, ge=1)
    dim_feedforward: int = Field(default=512, ge=16)
    n_encoder_layers: int = Field(default=2, ge=1)
    n_vae_encoder_layers: int = Field(default=2, ge=1)
    latent_dim: int = Field(default=16, ge=1)
    kl_weight: float = Field(default=10.0, ge=0)
    backbone: str = Field(default="resnet_omniact_tiny", description="a torchvision ResNet name, or the small "
                          "from-scratch one (omniact_lerobot.backbone)")
    log_every: int = Field(default=50, ge=1)
    max_minutes: Optional[float] = Field(default=None, gt=0, description="stop early after this wall time")


@dataclass
class TrainSummary:
    out: str
    steps: int
    wall_s: float
    s_per_step: float
    first_loss: float
    last_loss: float
    episodes: int
    frames: int
    losses: list[tuple[int, float]] = field(default_factory=list)


def _act_config(cfg: TrainConfig) -> Any:
    from lerobot.configs.types import NormalizationMode
    from lerobot.policies.act.configuration_act import ACTConfig

    if cfg.n_action_steps > cfg.chunk_size:
        raise ValueError(f"n_action_steps ({cfg.n_action_steps}) cannot exceed chunk_size ({cfg.chunk_size})")
    return ACTConfig(chunk_size=cfg.chunk_size, n_action_steps=cfg.n_action_steps, dim_model=cfg.dim_model,
                     n_heads=cfg.n_heads, dim_feedforward=cfg.dim_feedforward, n_encoder_layers=cfg.n_encoder_layers,
                     n_vae_encoder_layers=cfg.n_vae_encoder_layers, latent_dim=cfg.latent_dim,
                     kl_weight=cfg.kl_weight, vision_backbone=cfg.backbone, pretrained_backbone_weights=None, optimizer_lr=cfg.lr,
                     optimizer_lr_backbone=cfg.lr, device="cpu", push_to_hub=False,
                     # ACT's default leaves observation.environment_state (the detector features) unscaled
                     normalization_mapping={"VISUAL": NormalizationMode.MEAN_STD, "STATE": NormalizationMode.MEAN_STD,
                                            "ENV": NormalizationMode.MEAN_STD, "ACTION": NormalizationMode.MEAN_STD})


def train_policy(dataset_root: str | Path, out: str | Path, cfg: TrainConfig, *,
                 progress: Optional[Callable[[int, int, float], None]] = None) -> TrainSummary:
    """Train ACT on the dataset at ``dataset_root``; write the checkpoint to ``out``."""
    from ._compat import require_lerobot

    require_lerobot()
    import torch
    from lerobot.datasets.factory import resolve_delta_timestamps
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    root = Path(dataset_root)
    if not (root / "meta" / "info.json").is_file():
        raise FileNotFoundError(f"{root} is not a LeRobotDataset (no meta/info.json); record one with "
                                "`omniact lerobot record --out DIR`")
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    meta = LeRobotDatasetMetadata("local/dataset", root=root)
    policy_cfg = _act_config(cfg)
    policy = make_policy(policy_cfg, ds_meta=meta)
    pre, post = make_pre_post_processors(policy_cfg, dataset_stats=meta.stats)
    dataset = LeRobotDataset("local/dataset", root=root, delta_timestamps=resolve_delta_timestamps(policy_cfg, meta))
    loader = torch.utils.data.DataLoader(dataset, batch_size=cfg.batch_size, shuffle=True, drop_last=True,
                                         num_workers=cfg.workers, persistent_workers=cfg.workers > 0, generator=torch.Generator().manual_seed(cfg.seed))
    optim = torch.optim.AdamW(policy.get_optim_params(), lr=cfg.lr, weight_decay=policy_cfg.optimizer_weight_decay)
    policy.train()
    losses: list[tuple[int, float]] = []
    step, t0, running = 0, time.perf_counter(), []
    deadline = None if cfg.max_minutes is None else t0 + 60 * cfg.max_minutes
    while step < cfg.steps:
        for batch in loader:
            loss, _ = policy.forward(pre(batch))
            optim.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), 10.0)
            optim.step()
            step += 1
            running.append(loss.item())
            if step % cfg.log_every == 0 or step == cfg.steps or step == 1:
                losses.append((step, round(sum(running) / len(running), 5)))
                running = []
                if progress is not None:
                    progress(step, cfg.steps, losses[-1][1])
            if step >= cfg.steps or (deadline is not None and time.perf_counter() > deadline):
                break
        if deadline is not None and time.perf_counter() > deadline:
            break
    wall = time.perf_counter() - t0
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    policy.save_pretrained(out)
    pre.save_pretrained(out)
    post.save_pretrained(out)
    tasks = [str(t) for t in meta.tasks.index]
    summary = TrainSummary(out=str(out), steps=step, wall_s=round(wall, 1), s_per_step=round(wall / max(step, 1), 3),
                           first_loss=losses[0][1], last_loss=losses[-1][1], episodes=meta.total_episodes,
                           frames=meta.total_frames, losses=losses)
    # What the strategy needs besides the policy: the camera layout and the task it was trained for.
    info = {"tasks": tasks, "fps": meta.fps, "features": {k: v for k, v in meta.features.items()
                                                           if k.startswith(("observation", "action"))},
            "train": cfg.model_dump(), "summary": {k: v for k, v in asdict(summary).items() if k != "losses"}}
    (out / "omniact_lerobot.json").write_text(json.dumps(info, indent=1, default=str))
    return summary
