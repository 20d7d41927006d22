"""Load a LeRobot checkpoint folder (policy + pre/post-processors) with what
the rollout needs to know about it (its layout, fps and tasks)."""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .layout import Layout

__all__ = ["BUNDLED", "LoadedPolicy", "load_policy", "resolve_checkpoint"]

#: Checkpoints shipped in this package, by name.
BUNDLED = Path(__file__).with_name("checkpoints")
_cache: dict[str, "LoadedPolicy"] = {}
_lock = threading.Lock()


@dataclass
class LoadedPolicy:
    path: Path
    policy: Any
    pre: Any
    post: Any
    layout: Layout
    fps: int
    tasks: tuple[str, ...]
    ds_features: dict[str, dict]

    @property
    def lock(self) -> threading.Lock:
        # one rollout at a time per loaded policy: select_action keeps an action queue
        if not hasattr(self, "_lock"):
            self._lock = threading.Lock()
        return self._lock


def resolve_checkpoint(name: str) -> Path:
    """A checkpoint folder: a path, or the name of one bundled with this package."""
    if not name:
        raise LookupError("no checkpoint configured: set [settings.lerobot] checkpoint = \"PATH\" "
                          f"(bundled: {', '.join(sorted(p.name for p in BUNDLED.glob('*') if p.is_dir())) or 'none'})")
    path = Path(name).expanduser()
    if not path.is_dir() and (BUNDLED / name).is_dir():
        path = BUNDLED / name
    if not (path / "config.json").is_file():
        raise LookupError(f"{name}: not a LeRobot checkpoint folder (no config.json); train one with "
                          "`omniact lerobot train`")
    return path


def _detect(feats: dict[str, dict]) -> tuple[str, tuple[str, ...]]:
    """(item, cameras) of a features checkpoint, from its environment-state names (``front.cup_u``...)."""
    names = feats.get("observation.environment_state", {}).get("names") or []
    if not names:
        return ("", ())
    cams = tuple(dict.fromkeys(n.split(".", 1)[0] for n in names))
    item = names[0].split(".", 1)[1].rsplit("_", 1)[0]
    return (item, cams)


def load_policy(name: str) -> LoadedPolicy:
    """Load once per process; the same folder is shared by every rollout."""
    path = resolve_checkpoint(name)
    key = str(path.resolve())
    with _lock:
        if key in _cache:
            return _cache[key]
        from ._compat import require_lerobot

        require_lerobot()
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        cfg = PreTrainedConfig.from_pretrained(path)
        cfg.device = "cpu"
        policy = get_policy_class(cfg.type).from_pretrained(path, config=cfg)
        policy.eval()
        pre, post = make_pre_post_processors(cfg, pretrained_path=str(path))
        info_file = path / "omniact_lerobot.json"
        info = json.loads(info_file.read_text()) if info_file.is_file() else {}
        feats: dict[str, dict] = info.get("features") or {}
        state_names = feats.get("observation.state", {}).get("names") or []
        joints = tuple(n[:-4] for n in state_names if n.endswith(".pos"))
        cams = {k.split(".", 2)[2]: (int(v["shape"][0]), int(v["shape"][1]))
                for k, v in feats.items() if k.startswith("observation.images.")}
        loaded = LoadedPolicy(path=path, policy=policy, pre=pre, post=post, layout=Layout(joints, cams, _detect(feats)),
                              fps=int(info.get("fps", 10)), tasks=tuple(info.get("tasks", ())), ds_features=feats)
        _cache[key] = loaded
        return loaded
