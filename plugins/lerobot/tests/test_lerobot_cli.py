"""lerobot's own command-line tools against the simulator: ``lerobot-record
--robot.type=omniact`` and ``lerobot-eval --env.type=omniact``, each the real
console script in a subprocess, finding robot and env type through lerobot's
own plugin discovery (an installed distribution named ``lerobot_robot_*``),
driven by the bundled checkpoints; and the gymnasium env
under ``lerobot-eval`` checked by gymnasium's own env checker and by the
scripted expert (the oracle's success is what the env reports).
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.sim

HERE = Path(__file__).resolve().parent
PLUGINS = HERE.parents[1]
CHECKPOINT = PLUGINS / "lerobot" / "omniact_lerobot" / "checkpoints" / "act_cup_basket"
FEATURES_CHECKPOINT = CHECKPOINT.with_name("act_cup_basket_features")
DIST = "lerobot_robot_omniact"


def _script(name: str) -> str:
    path = Path(sys.executable).with_name(name)
    if not path.exists():
        pytest.skip(f"{name} is not installed beside {sys.executable} (the lerobot extra; scripts/setup.sh)")
    return str(path)


@pytest.fixture(scope="module")
def cli_env(lerobot: Any, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The environment of a lerobot-* subprocess in which its discovery finds ``lerobot_robot_omniact``.

    lerobot scans the installed distributions' *metadata*, so a package merely on the path is not
    found. Where setup has not installed the distribution yet (a venv made before it existed),
    pip installs it (no deps, from this tree) into a folder on the subprocess's path."""
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    try:
        importlib.metadata.distribution(DIST)
        return env
    except importlib.metadata.PackageNotFoundError:
        pass
    site, src = tmp_path_factory.mktemp("dist"), tmp_path_factory.mktemp("src") / DIST
    # from a copy: an in-tree build leaves an egg-info that would itself be "discovered" on the path
    shutil.copytree(PLUGINS / DIST, src, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    out = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                          "--no-index", "--target", str(site), str(src)],
                         capture_output=True, text=True, timeout=120, cwd=site)
    assert out.returncode == 0, out.stderr[-2000:]
    env["PYTHONPATH"] = os.pathsep.join([*filter(None, [env.get("PYTHONPATH")]), str(site)])
    return env


def _run(args: list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, capture_output=True, text=True, timeout=240, env=env, cwd=cwd)


def _why(proc: subprocess.CompletedProcess[str]) -> str:
    """The end of a failed run's log, without the video encoder's chatter."""
    lines = [ln for ln in proc.stderr.splitlines() if not ln.startswith("Svt[")]
    return "\n".join(lines[-60:])


def test_lerobot_record_drives_the_sim_robot_with_the_bundled_policy(cli_env: dict[str, str],
                                                                      tmp_path: Path) -> None:
    try:
        import rerun  # noqa: F401 - lerobot-record imports it at start
    except ImportError:
        pytest.skip("lerobot-record needs rerun-sdk (one of lerobot's deps): scripts/setup.sh installs it")
    root = tmp_path / "eval_ds"
    proc = _run([_script("lerobot-record"), "--robot.type=omniact", "--robot.seed=2000",
                 "--dataset.repo_id=local/eval_omniact", f"--dataset.root={root}",
                 "--dataset.single_task=put the cup in the basket", "--dataset.fps=10",
                 "--dataset.episode_time_s=1.5", "--dataset.num_episodes=1", "--dataset.push_to_hub=false",
                 "--play_sounds=false", f"--policy.path={CHECKPOINT}", "--policy.device=cpu"], cli_env, tmp_path)
    assert proc.returncode == 0, _why(proc)

    import av
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("local/eval_omniact", root=root)
    assert ds.num_episodes == 1 and ds.fps == 10 and ds.meta.robot_type == "omniact"
    assert 1 <= ds.num_frames <= 15, ds.num_frames  # at most 10 Hz for 1.5 s of wall time
    assert set(ds.meta.camera_keys) == {"observation.images.front", "observation.images.wrist"}
    rows = ds.hf_dataset.with_format("numpy")[:]
    state, action = rows["observation.state"], rows["action"]
    assert state.shape == action.shape == (ds.num_frames, 7)
    assert state[0][1] == pytest.approx(-1.9, abs=0.05)  # the tabletop's home pose: the sim arm answered
    assert ds.meta.tasks.index.tolist() == ["put the cup in the basket"]
    # every recorded frame is in the episode's video (decoded with PyAV: lerobot 0.4.4's own
    # decoders need torchcodec or torchvision < 0.25, neither of which runs beside this CPU torch)
    for key in ds.meta.camera_keys:
        with av.open(str(root / ds.meta.get_video_file_path(0, key))) as container:
            frames = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
        assert len(frames) == ds.num_frames and frames[0].shape == (64, 80, 3)


def test_lerobot_eval_reproduces_the_strategys_episode(cli_env: dict[str, str], tmp_path: Path) -> None:
    """The features checkpoint on layout 2000 with the env's detector features: the episode
    benchmarks/lerobot_eval.py records as a success through the ``lerobot`` strategy (same
    observations and gripper handling, tick for tick), scored by the oracle in lerobot-eval."""
    out = tmp_path / "eval"
    proc = _run([_script("lerobot-eval"), "--env.type=omniact", "--env.detector_features=true",
                 "--env.episode_length=200", "--eval.n_episodes=1", "--eval.batch_size=1",
                 f"--policy.path={FEATURES_CHECKPOINT}", "--policy.device=cpu", f"--output_dir={out}",
                 "--seed=2000"], cli_env, tmp_path)
    assert proc.returncode == 0, _why(proc)
    info = json.loads((out / "eval_info.json").read_text())
    assert info["per_task"][0]["task_group"] == "omniact"
    assert info["overall"]["n_episodes"] == 1 and info["overall"]["pc_success"] == 100.0, info["overall"]


@pytest.fixture
def tabletop_env(lerobot: Any) -> Any:
    import gymnasium as gym

    from omniact_lerobot.sim_env import OmniActEnvConfig, register_gym_env

    cfg = OmniActEnvConfig(episode_length=5)
    assert register_gym_env(cfg.task) == cfg.gym_id
    env = gym.make(cfg.gym_id, disable_env_checker=True, **cfg.gym_kwargs)
    yield env
    env.close()


def test_the_env_passes_gymnasiums_checker(tabletop_env: Any) -> None:
    """Spaces, reset/step signatures, seeding (the same seed gives the same episode), render."""
    from gymnasium.utils.env_checker import check_env

    check_env(tabletop_env.unwrapped, skip_render_check=False)


def test_the_env_reports_the_oracles_success(tabletop_env: Any) -> None:
    """Unsolved at reset; solved once the scripted expert's cup has lain in the basket for rest_s."""
    from omniact_sim_mujoco.expert import PickAndPlaceRun

    env = tabletop_env.unwrapped
    obs, info = env.reset(seed=1000)  # a training layout the expert solves
    assert not info["is_success"] and obs["pixels"]["front"].shape == (64, 80, 3)
    robot = env.robot
    result = PickAndPlaceRun(env.world, robot.arm, robot.gripper, "cup", "table", "basket").run()
    assert result.ok, result.message
    now = robot.get_observation()
    hold = [now[k] for k in robot.layout.motor_keys]
    for i in range(env.rest_steps):  # success once the cup has lain in the basket for rest_s
        _, reward, terminated, _, info = env.step(hold)
        assert info["is_success"] == terminated == (reward == 1.0) == (i == env.rest_steps - 1), i
