"""Shared fixtures: one tiny recorded dataset and one few-step checkpoint per
session (real lerobot, real MuJoCo), reused by the strategy and adapter tests."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Iterator

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")


def _lerobot_or_skip() -> None:
    from omniact_sdk.errors import MissingExtraError

    from omniact_lerobot._compat import require_lerobot

    try:
        require_lerobot()
    except MissingExtraError as exc:
        pytest.skip(f"the lerobot extra is not installed ({exc}); scripts/setup.sh installs it")


@pytest.fixture(scope="session")
def lerobot() -> Any:
    _lerobot_or_skip()
    import lerobot

    return lerobot


@pytest.fixture(scope="session")
def tiny_dataset(lerobot: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two expert episodes, front and wrist cameras at 32x40, recorded through the CLI."""
    from omniact_sdk.cli import main

    out = tmp_path_factory.mktemp("lerobot") / "ds"
    rc = main(["lerobot", "record", "--episodes", "2", "--out", str(out), "--seed0", "7", "--size", "32x40"])
    assert rc == 0
    return out


@pytest.fixture(scope="session")
def tiny_checkpoint(tiny_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Four training steps through the CLI: a checkpoint that loads and runs, not one that works."""
    from omniact_sdk.cli import main

    out = tmp_path_factory.mktemp("lerobot") / "ckpt"
    rc = main(["lerobot", "train", "--dataset", str(tiny_dataset), "--out", str(out), "--steps", "4",
               "--batch-size", "4", "--workers", "0"])
    assert rc == 0
    return out


@pytest.fixture
def make_world() -> Iterator[Callable[..., Any]]:
    from omniact_sim_mujoco.world import SimWorld

    made: list[Any] = []

    def make(seed: int = 0, **kwargs: Any) -> Any:
        w = SimWorld.tabletop(seed, **kwargs)
        made.append(w)
        return w

    yield make
    for w in made:
        w.close()


@pytest.fixture
def sim_devices(make_world: Callable[..., Any]) -> Iterator[dict[str, Any]]:
    """Active sim arm, gripper and the two cameras the tiny checkpoint was trained on."""
    from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper

    world = make_world(11)
    devices = {"arm": SimArm(world=world, name="arm"), "gripper": SimGripper(world=world, name="gripper"),
               "front": SimCamera(SimCameraConfig(camera="front", width=40, height=32), world=world, name="front"),
               "wrist": SimCamera(SimCameraConfig(camera="wrist", width=40, height=32), world=world, name="wrist")}
    for d in devices.values():
        d.configure()
        d.activate()
    yield devices
    for d in devices.values():
        d.shutdown()
