"""The learned verdict model: a tiny CNN (torch, CPU) that judges "achieved"
from before / after colour crops of the source and target regions of each
fixed camera, conditioned on the object's nominal colour.

It needs no hue threshold, so it judges white, grey and black objects too.
It was trained on simulator episodes labelled by the oracle, with domain
randomisation (object colours incl. white and black, lighting, camera noise,
camera pose jitter) on seeds disjoint from the evaluation sets
(``benchmarks/monitor_learned.py``, command in ``docs/executor.md``).

torch is an optional extra (``pip install 'omniact-sdk[monitor-learned]'``),
imported where used; without it the pixel tier is the fallback and this
module says which extra is missing.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

from .base import FrameSet, Monitor, MonitorError, NullSession, Verification, WatchSession, WatchTask, colour_frames
from .calibration import SceneCalibration
from .verdict import MovedObject, Verdict

if TYPE_CHECKING:
    import numpy as np

__all__ = ["CHECKPOINT", "CROP", "LearnedMonitor", "VerdictNet", "features", "load_model", "require_torch"]

#: The committed checkpoint (made by benchmarks/monitor_learned.py; the command is in docs/executor.md).
CHECKPOINT = Path(__file__).with_name("data") / "verdict_cnn.pt"
CROP = 32  # pixels per side of each region crop
CAMERAS = 2  # fixed cameras the model looks at (fewer: zero-padded)
CHANNELS = 12  # target before/after, source before/after, RGB each


def require_torch() -> Any:
    try:
        import torch
    except ImportError:
        raise MonitorError("the learned monitor needs torch: pip install 'omniact-sdk[monitor-learned]' "
                           "(on a CPU machine: pip install torch --index-url https://download.pytorch.org/whl/cpu)"
                           ) from None
    return torch


def _crop(image: "np.ndarray", box: Optional[tuple[int, int, int, int]]) -> "np.ndarray":
    import numpy as np

    import cv2

    if box is None:
        return np.zeros((CROP, CROP, 3), dtype=np.float32)
    x0, y0, x1, y1 = box
    return cv2.resize(image[y0:y1, x0:x1], (CROP, CROP), interpolation=cv2.INTER_AREA).astype(np.float32)


def features(cal: SceneCalibration, task: WatchTask, before: FrameSet, after: FrameSet,
             rgb: Optional[tuple[int, int, int]] = None) -> tuple["np.ndarray", "np.ndarray"]:
    """The model's input: (CAMERAS x 12 x CROP x CROP float32 crops, 3 nominal-colour floats).
    Each camera's crops are divided by the mean brightness of its *before* crops (lighting)."""
    import numpy as np

    before, after = colour_frames(before), colour_frames(after)
    if rgb is None:
        app = cal.appearance(task.item)
        if app is None:
            raise MonitorError(f"no nominal colour for {task.item!r} in the calibration")
        rgb = app.rgb
    out = np.zeros((CAMERAS, CHANNELS, CROP, CROP), dtype=np.float32)
    k = 0
    for cam in cal.fixed_cameras():
        f0, f1 = before.get(cam), after.get(cam)
        if f0 is None or f1 is None or k >= CAMERAS:
            continue
        h, w = f0.image.shape[:2]
        cc = cal.cameras[cam]
        tbox = cc.pixels(cal.region_name(task.target), w, h)
        if tbox is None:
            continue
        sbox = cc.pixels(cal.region_name(task.source), w, h) if task.source else None
        crops = [_crop(f0.image, tbox), _crop(f1.image, tbox), _crop(f0.image, sbox), _crop(f1.image, sbox)]
        scale = max(float(np.mean(crops[0])) + float(np.mean(crops[2])), 20.0) / 2
        out[k] = np.concatenate([c.transpose(2, 0, 1) for c in crops]) / scale - 1.0
        k += 1
    return out, np.asarray(rgb, dtype=np.float32) / 255.0


def _net() -> Any:
    torch = require_torch()
    nn = torch.nn

    class VerdictNet(nn.Module):
        """Shared conv trunk per camera (max over cameras). Besides the crops it sees what appeared
        in the target and what disappeared from the source (after - before), and the nominal colour
        as constant planes, so early layers can match "what left the source" with "what arrived"."""

        def __init__(self) -> None:
            super().__init__()
            self.trunk = nn.Sequential(
                nn.Conv2d(CHANNELS + 6 + 3, 24, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
                nn.Conv2d(24, 32, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
                nn.Conv2d(32, 48, 3, padding=1), nn.ReLU(), nn.AdaptiveMaxPool2d(1), nn.Flatten())
            self.head = nn.Sequential(nn.Dropout(0.2), nn.Linear(48, 32), nn.ReLU(), nn.Linear(32, 1))

        def forward(self, crops: Any, rgb: Any) -> Any:
            b, c = crops.shape[:2]
            x = crops.reshape(b * c, *crops.shape[2:])
            diff = torch.cat([x[:, 3:6] - x[:, 0:3], x[:, 9:12] - x[:, 6:9]], dim=1)
            planes = rgb.repeat_interleave(c, dim=0)[:, :, None, None].expand(-1, -1, *x.shape[2:])
            per = self.trunk(torch.cat([x, diff, planes], dim=1)).reshape(b, c, -1)
            present = (crops.reshape(b, c, -1).abs().sum(-1, keepdim=True) > 0).float()
            feat = (per * present - 1e4 * (1 - present)).max(dim=1).values  # cameras without a view drop out
            return self.head(feat).squeeze(-1)

    return VerdictNet


def VerdictNet() -> Any:  # noqa: N802 - a factory that reads like the class it builds
    return _net()()


def load_model(path: Union[str, Path, None] = None) -> Any:
    torch = require_torch()
    p = Path(path) if path else CHECKPOINT
    if not p.is_file():
        raise MonitorError(f"no learned-monitor checkpoint at {p}: train one with "
                           f"python benchmarks/monitor_learned.py train (docs/executor.md)")
    state = torch.load(p, map_location="cpu", weights_only=True)
    net = VerdictNet()
    net.load_state_dict(state["model"] if "model" in state else state)
    net.eval()
    return net


class LearnedMonitor(Monitor):
    """The learned tier alone (post-action checks; it does not watch)."""

    name = "learned"

    def __init__(self, calibration: Any = None, checkpoint: Union[str, Path, None] = None,
                 threads: int = 1, net: Any = None) -> None:
        """``net``: an already loaded model (:func:`load_model`) to share between monitors."""
        if calibration is None:
            raise MonitorError("the learned monitor needs a scene calibration (regions, object colours)")
        self.calibration = (calibration if isinstance(calibration, SceneCalibration)
                            else SceneCalibration.load(calibration))
        torch = require_torch()
        torch.set_num_threads(max(1, int(threads)))
        self.net = net if net is not None else load_model(checkpoint)

    def begin(self, task: WatchTask, before: FrameSet) -> WatchSession:
        return NullSession()

    def probability(self, task: WatchTask, before: FrameSet, after: FrameSet) -> float:
        torch = require_torch()
        crops, rgb = features(self.calibration, task, before, after)
        with torch.inference_mode():
            logit = self.net(torch.from_numpy(crops)[None], torch.from_numpy(rgb)[None])
        return float(torch.sigmoid(logit)[0])

    def verify(self, task: WatchTask, before: FrameSet, during: Sequence[FrameSet], after: FrameSet) -> Verification:
        t0 = time.perf_counter()
        if not task.is_manipulation:
            v = Verdict(observed_changes=["not a pick-and-place: the learned model does not judge it"],
                        state_update="no judgement", confidence="low")
            return Verification(self.name, v, None, time.perf_counter() - t0)
        p = self.probability(task, before, after)
        achieved = p >= 0.5
        confidence = "high" if p >= 0.9 or p <= 0.1 else "medium" if p >= 0.75 or p <= 0.25 else "low"
        item, src, dst = task.item, task.source or "its place", task.target
        verdict = Verdict(
            observed_changes=[f"learned model: the {item} {'arrived in' if achieved else 'is not in'} the {dst} "
                              f"(p = {p:.2f})"],
            objects_moved_or_removed=[MovedObject(object=item, from_=src, to=dst, evidence=f"p = {p:.2f}")]
            if achieved else [],
            objects_remaining=[f"{item}: in the {dst}"] if achieved else [],
            action_context_used=True, contradicts_requested_action=not achieved,
            state_update=f"The {item} is in the {dst}." if achieved else f"The {item} did not arrive in the {dst}.",
            confidence=confidence)  # type: ignore[arg-type]
        return Verification(self.name, verdict, achieved, time.perf_counter() - t0, {"p_achieved": round(p, 4)})
