"""The simulated tabletop as a gymnasium env and a LeRobot ``EnvConfig``
(env type ``omniact``), so ``lerobot-eval`` can score a policy in it.

One episode: a fresh seeded tabletop (the seed ``lerobot-eval`` passes to
``reset``), an :class:`~omniact_lerobot.robot.OmniActRobot` over its sim arm,
gripper and cameras, and one ``1/fps`` of simulated time per ``step``. The
env steps the world itself (the background ticker stays out), so an episode
is reproducible tick for tick and runs as fast as the CPU allows. Success is
the oracle's: the item has lain in the target, not held, for ``rest_s``
(a cup that drops through the basket's rim onto the floor is no success).

Observations are in the keys ``lerobot.envs.utils.preprocess_observation``
maps: ``agent_pos`` (the joints and the gripper width, the dataset's
``observation.state``) and ``pixels/<camera>`` (``observation.images.<camera>``);
actions are the dataset's ``action`` vector (joint targets, gripper width).
With ``detector_features`` the env also gives ``environment_state``
(``observation.environment_state``): the colour detector's item centroid and
size in each scene camera (:mod:`.features`), what the ``*_features``
checkpoints read.

Importing this module needs the ``lerobot`` extra (gymnasium comes with lerobot).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any, Optional

from ._compat import require_lerobot

require_lerobot()

import gymnasium as gym  # noqa: E402 - after the CPU fixes above
import numpy as np  # noqa: E402
from lerobot.configs.types import FeatureType, PolicyFeature  # noqa: E402
from lerobot.envs.configs import EnvConfig  # noqa: E402

from .features import detect, feature_names  # noqa: E402
from .recorder import task_text  # noqa: E402
from .robot import robot_classes  # noqa: E402

__all__ = ["ENV_TYPE", "GYM_NAMESPACE", "OmniActEnvConfig", "OmniActTabletopEnv", "register_gym_env"]

ENV_TYPE = "omniact"
GYM_NAMESPACE = "omniact"


class OmniActTabletopEnv(gym.Env):
    """Pick ``item`` from ``source`` and put it in ``target`` on the MuJoCo tabletop."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, item: str = "cup", source: str = "table", target: str = "basket",
                 scene_cameras: tuple[str, ...] = ("front", "wrist"), height: int = 64, width: int = 80,
                 fps: int = 10, render_mode: Optional[str] = "rgb_array", render_camera: str = "front",
                 render_height: int = 128, render_width: int = 160, open_above: float = 0.03,
                 gripper_deadband: float = 0.004, detector_features: bool = False, rest_s: float = 0.5) -> None:
        from omniact_sim_mujoco.mjcf_ur5e import JOINT_LIMITS

        self.item, self.source, self.target = item, source, target
        self.scene_cameras = tuple(scene_cameras)
        self.height, self.width, self.fps = height, width, fps
        self.render_mode, self.render_camera = render_mode, render_camera
        self.render_size = (render_height, render_width)
        # the lerobot strategy's gripper handling, so a checkpoint behaves here as it does as pick_and_place
        self.open_above, self.gripper_deadband = open_above, gripper_deadband
        self.detector_features = detector_features
        self.rest_steps = max(1, round(rest_s * fps))
        self._resting = 0  # consecutive steps with the item in the target, not held
        self.metadata = {**self.metadata, "render_fps": fps}
        self.task = self.task_description = task_text(item, target)  # what lerobot-eval gives the policy
        # joints (rad) then the gripper width (m; the sim fingers open to 0.085)
        lo = np.asarray([a for a, _ in JOINT_LIMITS] + [0.0], np.float32)
        hi = np.asarray([b for _, b in JOINT_LIMITS] + [0.1], np.float32)
        spaces: dict[str, gym.Space] = {
            "agent_pos": gym.spaces.Box(lo, hi),
            "pixels": gym.spaces.Dict({c: gym.spaces.Box(0, 255, (height, width, 3), np.uint8)
                                       for c in self.scene_cameras}),
        }
        if detector_features:  # centroid u, v in [-0.5, 0.5] of the frame, sqrt of the area share in [0, 1]
            n_env = len(feature_names(item, self.scene_cameras))
            spaces["environment_state"] = gym.spaces.Box(-0.5, 1.0, (n_env,), np.float32)
        self.observation_space = gym.spaces.Dict(spaces)
        self.action_space = gym.spaces.Box(lo, hi)
        self.robot: Any = None
        self._obj = item
        self._stack = contextlib.ExitStack()

    # -- gymnasium API ----------------------------------------------------------
    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        self._release()
        layout_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        config_cls, robot_cls = robot_classes()
        self.robot = robot_cls(config_cls(seed=layout_seed, scene_cameras=self.scene_cameras, height=self.height,
                                          width=self.width, realtime_factor=None, open_above=self.open_above,
                                          gripper_deadband=self.gripper_deadband))
        self.robot.connect()
        self._resting = 0
        self._stack.enter_context(self.world.driving())  # this env steps the world, nobody else
        from omniact_sim_mujoco.expert import resolve_item

        self._obj = resolve_item(self.world, self.item, self.source) or self.item  # the instance, fixed at the start
        return self._observation(), {"is_success": False, "seed": layout_seed}

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        from omniact_sdk.hal import SafetyLimitError

        a = np.asarray(action, dtype=np.float64).reshape(-1)
        try:
            self.robot.send_action(dict(zip(self.robot.layout.motor_keys, a.tolist())))
        except SafetyLimitError as exc:  # outside the workspace: the episode ends, failed
            return self._observation(), 0.0, True, False, {"is_success": False, "error": str(exc)}
        self.world.run_for(1.0 / self.fps)
        self._resting = self._resting + 1 if self.in_target() else 0
        ok = self._resting >= self.rest_steps
        return self._observation(), float(ok), ok, False, {"is_success": ok}

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode != "rgb_array" or self.robot is None:
            return None
        h, w = self.render_size
        return self.world.render(self.render_camera, width=w, height=h)

    def close(self) -> None:
        self._release()

    # -- helpers ------------------------------------------------------------------
    @property
    def world(self) -> Any:
        return self.robot._world

    def in_target(self) -> bool:
        """The oracle's view now: the item is in the target and not held."""
        if self._obj not in self.world.object_names():
            return False
        return self.world.oracle().location(self._obj) == self.target and not self.world.gripper_truth().holding

    def _observation(self) -> dict[str, Any]:
        obs = self.robot.get_observation()
        state = np.asarray([obs[k] for k in self.robot.layout.motor_keys], np.float32)
        out: dict[str, Any] = {"agent_pos": state,
                               "pixels": {c: np.ascontiguousarray(obs[c]) for c in self.scene_cameras}}
        if self.detector_features:
            det = detect(self.item, out["pixels"])
            out["environment_state"] = np.asarray([det[n] for n in feature_names(self.item, self.scene_cameras)],
                                                  np.float32)
        return out

    def _release(self) -> None:
        self._stack.close()
        if self.robot is not None:
            if self.robot.is_connected:
                self.robot.disconnect()
            self.robot.close()
            self.robot = None


def register_gym_env(task: str = "PickPlace-v0") -> str:
    """Register ``omniact/<task>`` with gymnasium (once); returns the id."""
    gym_id = f"{GYM_NAMESPACE}/{task}"
    if gym_id not in gym.registry:
        gym.register(id=gym_id, entry_point=f"{__name__}:OmniActTabletopEnv")
    return gym_id


@EnvConfig.register_subclass(ENV_TYPE)
@dataclass
class OmniActEnvConfig(EnvConfig):
    """``--env.type=omniact``: the tabletop env above; the defaults match the bundled
    ``act_cup_basket`` checkpoint (front and wrist cameras at 64 x 80, 10 Hz)."""

    task: Optional[str] = "PickPlace-v0"
    fps: int = 10
    episode_length: int = 250  # steps: 25 s at 10 Hz, the lerobot strategy's max_seconds
    item: str = "cup"
    source: str = "table"
    target: str = "basket"
    scene_cameras: tuple[str, ...] = ("front", "wrist")
    height: int = 64
    width: int = 80
    render_height: int = 128
    render_width: int = 160
    open_above: float = 0.03
    gripper_deadband: float = 0.004
    rest_s: float = 0.5  # success: the item lay this long in the target, not held
    detector_features: bool = False  # add observation.environment_state (the *_features checkpoints)
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from .layout import Layout

        n = len(Layout(tuple(_joints())).motor_keys)
        self.features = {"action": PolicyFeature(type=FeatureType.ACTION, shape=(n,)),
                         "agent_pos": PolicyFeature(type=FeatureType.STATE, shape=(n,))}
        self.features_map = {"action": "action", "agent_pos": "observation.state"}
        for cam in self.scene_cameras:
            self.features[f"pixels/{cam}"] = PolicyFeature(type=FeatureType.VISUAL, shape=(self.height, self.width, 3))
            self.features_map[f"pixels/{cam}"] = f"observation.images.{cam}"
        if self.detector_features:
            n_env = len(feature_names(self.item, self.scene_cameras))
            self.features["environment_state"] = PolicyFeature(type=FeatureType.ENV, shape=(n_env,))
            self.features_map["environment_state"] = "observation.environment_state"

    @property
    def package_name(self) -> str:
        return "lerobot_robot_omniact"  # imported by make_env if the gym id is not registered yet

    @property
    def gym_id(self) -> str:
        return f"{GYM_NAMESPACE}/{self.task}"

    @property
    def gym_kwargs(self) -> dict:
        return {"item": self.item, "source": self.source, "target": self.target,
                "scene_cameras": tuple(self.scene_cameras), "height": self.height, "width": self.width,
                "fps": self.fps, "render_height": self.render_height, "render_width": self.render_width,
                "open_above": self.open_above, "gripper_deadband": self.gripper_deadband,
                "detector_features": self.detector_features, "rest_s": self.rest_s,
                "max_episode_steps": self.episode_length}


def _joints() -> tuple[str, ...]:
    from omniact_sim_mujoco.mjcf_ur5e import JOINTS

    return tuple(JOINTS)
