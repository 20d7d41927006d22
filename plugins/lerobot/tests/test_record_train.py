"""Record -> LeRobotDataset -> train, through the ``omniact lerobot`` command."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.sim


def test_dataset_loads_back_with_lerobot(tiny_dataset: Path) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("omniact/sim_pick_place", root=tiny_dataset)
    assert ds.num_episodes == 2
    assert ds.fps == 10
    assert list(ds.meta.tasks.index) == ["put the cup in the basket"]
    names = ds.features["observation.state"]["names"]
    assert names[-1] == "gripper.width" and names[0].endswith(".pos") and len(names) == 7
    assert ds.features["action"]["names"] == names
    for cam in ("front", "wrist"):
        assert ds.features[f"observation.images.{cam}"]["shape"] == (32, 40, 3)
    first, second = ds[0], ds[1]
    assert first["observation.images.front"].shape == (3, 32, 40)
    assert first["task"] == "put the cup in the basket"
    # the action is the next frame's joints (the gripper column is the command, not the width)
    assert first["action"][:6].tolist() == pytest.approx(second["observation.state"][:6].tolist(), abs=1e-5)
    # the expert closes the gripper during the episode and the stats saw it
    ep0 = [ds[i]["action"][6].item() for i in range(ds.meta.episodes["length"][0])]
    assert min(ep0) == 0.0 and max(ep0) > 0.03
    assert set(ds.meta.stats) >= {"observation.state", "action", "observation.images.front"}


def test_lerobot_stats_tool_reads_it(tiny_dataset: Path) -> None:
    """lerobot's own stats code recomputes what the dataset stored."""
    import numpy as np
    from lerobot.datasets.compute_stats import get_feature_stats
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("omniact/sim_pick_place", root=tiny_dataset)
    states = np.stack([ds[i]["observation.state"].numpy() for i in range(len(ds))])
    stats = get_feature_stats(states, axis=0, keepdims=False)
    assert np.allclose(stats["mean"], ds.meta.stats["observation.state"]["mean"], atol=1e-4)


def test_lerobot_visualiser_reads_it(tiny_dataset: Path, tmp_path: Path) -> None:
    """lerobot's own visualiser (``lerobot-dataset-viz``, the console script) logs an episode to a
    Rerun recording file, with no display."""
    import os

    pytest.importorskip("rerun", reason="rerun-sdk is not installed (scripts/setup.sh installs it with lerobot)")
    script = Path(sys.executable).with_name("lerobot-dataset-viz")
    if not script.exists():
        pytest.skip(f"lerobot-dataset-viz is not installed beside {sys.executable}")
    out = subprocess.run([str(script), "--repo-id", "omniact/sim_pick_place", "--root", str(tiny_dataset),
                          "--episode-index", "0", "--mode", "local", "--save", "1", "--output-dir", str(tmp_path),
                          "--num-workers", "0"],
                         capture_output=True, text=True, timeout=180, env={**os.environ, "HF_HUB_OFFLINE": "1"})
    assert out.returncode == 0, out.stderr[-2000:]
    recordings = list(tmp_path.glob("*.rrd"))
    assert len(recordings) == 1 and recordings[0].stat().st_size > 10_000


def test_checkpoint_is_a_lerobot_checkpoint(tiny_checkpoint: Path) -> None:
    from lerobot.policies.act.modeling_act import ACTPolicy

    for name in ("config.json", "model.safetensors", "policy_preprocessor.json", "policy_postprocessor.json"):
        assert (tiny_checkpoint / name).is_file(), name
    policy = ACTPolicy.from_pretrained(tiny_checkpoint)
    assert policy.config.pretrained_backbone_weights is None
    info = json.loads((tiny_checkpoint / "omniact_lerobot.json").read_text())
    assert info["tasks"] == ["put the cup in the basket"] and info["summary"]["steps"] == 4
    assert all(loss == loss for loss in (info["summary"]["first_loss"], info["summary"]["last_loss"]))  # not NaN


def test_record_refuses_to_overwrite(tiny_dataset: Path, capsys: Any) -> None:
    from omniact_sdk.cli import main

    assert main(["lerobot", "record", "--episodes", "1", "--out", str(tiny_dataset)]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_train_on_a_folder_that_is_no_dataset(tmp_path: Path, capsys: Any, lerobot: Any) -> None:
    from omniact_sdk.cli import main

    assert main(["lerobot", "train", "--dataset", str(tmp_path), "--out", str(tmp_path / "c"), "--steps", "1"]) == 2
    assert "not a LeRobotDataset" in capsys.readouterr().err


def test_missing_extra_names_itself(tmp_path: Path) -> None:
    """Without lerobot installed the error says which extra to install (a fresh interpreter where
    ``import lerobot`` fails)."""
    code = ("import sys; sys.modules['lerobot'] = None\n"
            "from omniact_lerobot._compat import require_lerobot\n"
            "try:\n    require_lerobot()\nexcept ImportError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "pip install 'omniact-lerobot[lerobot]'" in out.stdout, out.stderr


def test_torchvision_imports_beside_cpu_torch(lerobot: Any) -> None:
    """The start-up hook (what setup's .pth line installs) lets a fresh interpreter import
    torchvision, and with it transformers' model classes, before anything of lerobot's ran."""
    code = ("from omniact_lerobot.torchvision_ops import install\ninstall()\n"
            "import torchvision, torchvision.transforms.v2\nprint('ok', torchvision.__version__)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.startswith("ok"), out.stderr[-2000:]
