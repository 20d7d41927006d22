"""Image-derived features for a policy: where the item is in each camera frame.

A classical colour detector (the monitor's own ``hue_mask``) runs over the
same camera frames the image policy sees and gives, per camera, the item's
centroid of the largest blob of its colour (``u``, ``v``, in [-0.5, 0.5] of
the image) and the square root of that blob's pixel share (``area``; 0 with ``u = v = 0`` when it is not in view). This
is perception from pixels, not simulator state: the policy's
``observation.environment_state``. It exists because ACT trained from scratch
on 60 demos at 64x80 for a CPU half-hour does not learn to localise a cup
that covers 13 pixels of the front image (it replays the average trajectory).

``derive_dataset`` makes a features dataset from an image dataset recorded by
:mod:`.recorder` (same frames, so the features equal what the strategy
computes at run time), with lerobot's dataset API.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Sequence

if TYPE_CHECKING:
    import numpy as np

__all__ = ["ENV_KEY", "ITEM_COLOURS", "derive_dataset", "detect", "feature_names"]

ENV_KEY = "observation.environment_state"
#: The nominal RGB of the items a detector can find (the sim's object colours: scene.OBJECT_KINDS).
ITEM_COLOURS: dict[str, tuple[int, int, int]] = {"cup": (217, 51, 64)}
_PARTS = ("u", "v", "area")
MIN_PIXELS = 3  # a blob smaller than this is not the item


def feature_names(item: str, cameras: Sequence[str]) -> list[str]:
    """``<camera>.<item>_u``, ``_v``, ``_area`` for each camera, in order."""
    return [f"{cam}.{item}_{p}" for cam in cameras for p in _PARTS]


def _hsv_of(rgb: tuple[int, int, int]) -> tuple[int, int]:
    import numpy as np

    import cv2

    h, s, _ = cv2.cvtColor(np.array([[rgb]], np.uint8), cv2.COLOR_RGB2HSV)[0, 0]
    return int(h), int(s)


def detect(item: str, images: Mapping[str, "np.ndarray"]) -> dict[str, float]:
    """The item's features in each ``H x W x 3`` RGB frame, keyed as :func:`feature_names`."""
    import numpy as np

    import cv2

    from omniact_sdk.monitors.appearance import hue_mask

    if item not in ITEM_COLOURS:
        raise ValueError(f"no detector colour for {item!r}; known: {', '.join(sorted(ITEM_COLOURS))}")
    hue, sat = _hsv_of(ITEM_COLOURS[item])
    out: dict[str, float] = {}
    for cam, img in images.items():
        h, w = img.shape[:2]
        mask = hue_mask(cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2HSV), hue, sat)
        # the largest blob: pixel noise makes scattered single hits that would drag a plain centroid
        n, _labels, stats, centres = cv2.connectedComponentsWithStats(mask, connectivity=8)
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA])) if n > 1 else 0
        area = int(stats[best, cv2.CC_STAT_AREA]) if best else 0
        seen = area >= MIN_PIXELS
        out[f"{cam}.{item}_u"] = float(centres[best][0] / w - 0.5) if seen else 0.0
        out[f"{cam}.{item}_v"] = float(centres[best][1] / h - 0.5) if seen else 0.0
        out[f"{cam}.{item}_area"] = float(np.sqrt(area / (h * w))) if seen else 0.0
    return out


def env_feature(names: Sequence[str]) -> dict[str, Any]:
    return {"dtype": "float32", "shape": (len(names),), "names": list(names)}


def derive_dataset(src: str | Path, out: str | Path, *, item: str = "cup", cameras: Sequence[str] = ("front", "wrist"),
                   keep_images: bool = False, overwrite: bool = False,
                   progress: Optional[Callable[[int, int], None]] = None) -> dict[str, Any]:
    """A copy of the dataset at ``src`` with the detector's features as ``observation.environment_state``
    (the raw images dropped unless ``keep_images``)."""
    from ._compat import require_lerobot

    require_lerobot()
    import numpy as np

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(out)
    if root.exists():
        if not overwrite:
            raise FileExistsError(f"{root} exists; pass overwrite=True to replace it")
        shutil.rmtree(root)
    ds = LeRobotDataset("local/source", root=Path(src))
    missing = [c for c in cameras if f"observation.images.{c}" not in ds.meta.features]
    if missing:
        raise ValueError(f"{src} has no images from {', '.join(missing)}")
    names = feature_names(item, cameras)
    feats = {k: v for k, v in ds.meta.features.items()
             if k in ("action", "observation.state") or (keep_images and k.startswith("observation.images."))}
    feats[ENV_KEY] = env_feature(names)
    dst = LeRobotDataset.create(repo_id=ds.meta.repo_id, fps=ds.meta.fps, features=feats, root=root,
                                robot_type=ds.meta.robot_type, use_videos=False, image_writer_threads=0)
    hf = ds.hf_dataset.with_format(None)
    episodes = ds.meta.total_episodes
    for ep in range(episodes):
        start = int(ds.meta.episodes["dataset_from_index"][ep])
        stop = int(ds.meta.episodes["dataset_to_index"][ep])
        for i in range(start, stop):
            row = hf[i]
            images = {c: np.asarray(row[f"observation.images.{c}"].convert("RGB")) for c in cameras}
            det = detect(item, images)
            frame: dict[str, Any] = {"action": np.asarray(row["action"], np.float32),
                                     "observation.state": np.asarray(row["observation.state"], np.float32),
                                     ENV_KEY: np.asarray([det[n] for n in names], np.float32),
                                     "task": ds.meta.tasks.index[int(row["task_index"])]}
            if keep_images:
                frame.update({f"observation.images.{c}": images[c] for c in cameras})
            dst.add_frame(frame)
        dst.save_episode()
        if progress is not None:
            progress(ep + 1, episodes)
    dst.finalize()
    return {"root": str(root), "episodes": episodes, "frames": ds.meta.total_frames, "features": names}
