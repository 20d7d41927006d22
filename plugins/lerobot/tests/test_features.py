"""The detector-features variant: the cup's blob in rendered frames, a
features dataset derived from an image dataset with lerobot's API, and a
features checkpoint driven by the strategy from live camera frames."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import pytest

pytestmark = pytest.mark.sim


def _frames(world: Any, cams: tuple[str, ...] = ("front", "wrist"), h: int = 64, w: int = 80) -> dict[str, Any]:
    return {c: world.render(c, w, h) for c in cams}


def test_detector_finds_the_cup_where_it_stands(make_world: Callable[..., Any]) -> None:
    import numpy as np

    from omniact_lerobot.features import detect, feature_names

    a, b = make_world(2000), make_world(2003)
    fa, fb = detect("cup", _frames(a)), detect("cup", _frames(b))
    assert list(fa) == feature_names("cup", ("front", "wrist"))
    for f in (fa, fb):
        assert f["front.cup_area"] > 0 and f["wrist.cup_area"] > 0
        assert all(-0.5 <= f[k] <= 0.5 for k in f if k.endswith(("_u", "_v")))
    # the cup stands elsewhere in the two layouts, and the features say so
    assert abs(fa["wrist.cup_u"] - fb["wrist.cup_u"]) + abs(fa["wrist.cup_v"] - fb["wrist.cup_v"]) > 0.02
    blank = detect("cup", {"front": np.full((64, 80, 3), 128, np.uint8)})
    assert blank == {"front.cup_u": 0.0, "front.cup_v": 0.0, "front.cup_area": 0.0}


def test_pixel_noise_does_not_drag_the_centroid(make_world: Callable[..., Any]) -> None:
    import numpy as np

    from omniact_lerobot.features import detect

    clean = _frames(make_world(2003))
    rng = np.random.default_rng(0)
    noisy = {c: np.clip(img + rng.normal(0, 12, img.shape), 0, 255).astype(np.uint8) for c, img in clean.items()}
    fc, fn = detect("cup", clean), detect("cup", noisy)
    for k in fc:
        assert abs(fc[k] - fn[k]) < 0.02, (k, fc[k], fn[k])


def test_unknown_item_is_refused() -> None:
    import numpy as np

    from omniact_lerobot.features import detect

    with pytest.raises(ValueError, match="no detector colour for 'kettle'"):
        detect("kettle", {"front": np.zeros((8, 8, 3), np.uint8)})


@pytest.fixture(scope="module")
def features_dataset(tiny_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    from omniact_sdk.cli import main

    out = tmp_path_factory.mktemp("lerobot") / "features"
    assert main(["lerobot", "features", "--dataset", str(tiny_dataset), "--out", str(out)]) == 0
    return out


def test_features_dataset_matches_the_run_time_detector(tiny_dataset: Path, features_dataset: Path) -> None:
    import numpy as np

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from omniact_lerobot.features import ENV_KEY, detect

    src = LeRobotDataset("local/src", root=tiny_dataset)
    ds = LeRobotDataset("local/features", root=features_dataset)
    assert ds.meta.total_frames == src.meta.total_frames and ds.meta.total_episodes == 2
    assert not [k for k in ds.meta.features if k.startswith("observation.images.")]
    names = ds.meta.features[ENV_KEY]["names"]
    assert names == ["front.cup_u", "front.cup_v", "front.cup_area", "wrist.cup_u", "wrist.cup_v", "wrist.cup_area"]
    for i in (0, src.meta.total_frames // 2):
        row = src.hf_dataset.with_format(None)[i]
        want = detect("cup", {c: np.asarray(row[f"observation.images.{c}"].convert("RGB")) for c in ("front", "wrist")})
        got = ds[i][ENV_KEY].numpy()
        assert np.allclose(got, [want[n] for n in names], atol=1e-6)
        assert np.allclose(ds[i]["action"].numpy(), src[i]["action"].numpy())


def test_features_dataset_refuses_missing_camera(tiny_dataset: Path, tmp_path: Path, capsys: Any) -> None:
    from omniact_sdk.cli import main

    rc = main(["lerobot", "features", "--dataset", str(tiny_dataset), "--out", str(tmp_path / "x"), "--cameras", "side"])
    assert rc == 2 and "has no images from side" in capsys.readouterr().err


def test_strategy_runs_a_features_checkpoint(features_dataset: Path, sim_devices: dict[str, Any],
                                             tmp_path: Path) -> None:
    from omniact_sdk.cli import main
    from omniact_sdk.physical import PickAndPlace, PickAndPlaceParams
    from omniact_sdk.physical.strategies import STRATEGY_BOOK, StrategyBook
    from omniact_sdk.skills import SkillContext
    from omniact_sim_mujoco.strategies import ScriptedExpertGrasp

    from omniact_lerobot.checkpoint import load_policy
    from omniact_lerobot.strategy import LeRobotGrasp

    ckpt = tmp_path / "ckpt"
    assert main(["lerobot", "train", "--dataset", str(features_dataset), "--out", str(ckpt), "--steps", "4",
                 "--batch-size", "4", "--workers", "0"]) == 0
    loaded = load_policy(str(ckpt))
    assert loaded.layout.cameras == {} and loaded.layout.detect == ("cup", ("front", "wrist"))
    ctx = SkillContext(devices=sim_devices, settings={"skills": {"pick_and_place": "lerobot"},
                                                      "lerobot": {"checkpoint": str(ckpt), "max_seconds": 1.0}})
    ctx.resources[STRATEGY_BOOK] = StrategyBook([ScriptedExpertGrasp(), LeRobotGrasp()])
    result = PickAndPlace().execute(PickAndPlaceParams(item_name="cup", source="table", target="basket"), ctx)
    assert result.code.value in ("FAILED", "TIMEOUT") and result.data["ticks"] == 10, result
    # without the cameras the detector reads, it says which one is missing
    devices = {k: v for k, v in sim_devices.items() if k != "wrist"}
    ctx2 = SkillContext(devices=devices, settings=ctx.settings)
    ctx2.resources[STRATEGY_BOOK] = ctx.resources[STRATEGY_BOOK]
    result = PickAndPlace().execute(PickAndPlaceParams(item_name="cup", source="table", target="basket"), ctx2)
    assert result.code.value == "UNAVAILABLE" and "camera 'wrist'" in result.message
