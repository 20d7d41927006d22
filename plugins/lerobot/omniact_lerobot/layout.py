"""The one observation/action layout shared by the recorder, the trainer, the
``lerobot`` strategy and the Robot adapters, in LeRobot's flat-dict words:

- observation: ``<joint>.pos`` (rad) for each arm joint, ``gripper.width`` (m),
  and one ``H x W x 3`` image per camera;
- action: ``<joint>.pos`` (the next joint targets, rad) and ``gripper.width``
  (the commanded finger opening, m; 0 = close with the grip force);
- optionally (the features variant) ``observation.environment_state``: a
  colour detector's item centroid and size in each of ``detect``'s camera
  frames (:mod:`.features`), computed from the pixels at every tick.

``hw_to_dataset_features`` turns these into the dataset's
``observation.state`` / ``observation.images.<camera>`` / ``action``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

__all__ = ["GRIPPER_KEY", "Layout"]

GRIPPER_KEY = "gripper.width"


@dataclass(frozen=True)
class Layout:
    joints: tuple[str, ...]
    cameras: Mapping[str, tuple[int, int]] = field(default_factory=dict)  # name -> (height, width)
    #: (item, cameras) whose frames feed the detector features; empty: no features
    detect: tuple[str, tuple[str, ...]] = ("", ())

    @property
    def env_keys(self) -> list[str]:
        from .features import feature_names

        item, cams = self.detect
        return feature_names(item, cams) if item else []

    @property
    def read_cameras(self) -> tuple[str, ...]:
        """Every camera an observation reads: the image inputs, then the detector's."""
        return tuple(dict.fromkeys([*self.cameras, *self.detect[1]]))

    @property
    def motor_keys(self) -> tuple[str, ...]:
        return tuple(f"{j}.pos" for j in self.joints) + (GRIPPER_KEY,)

    @property
    def observation_features(self) -> dict[str, Any]:
        feats: dict[str, Any] = {k: float for k in self.motor_keys}
        feats.update({cam: (h, w, 3) for cam, (h, w) in self.cameras.items()})
        return feats

    @property
    def action_features(self) -> dict[str, Any]:
        return {k: float for k in self.motor_keys}

    # -- flat dicts <-> vectors -----------------------------------------------
    def state_dict(self, joints: Sequence[float], width: float) -> dict[str, float]:
        if len(joints) != len(self.joints):
            raise ValueError(f"expected {len(self.joints)} joint values, got {len(joints)}")
        return {**{f"{j}.pos": float(v) for j, v in zip(self.joints, joints)}, GRIPPER_KEY: float(width)}

    def split_action(self, action: Mapping[str, float]) -> tuple[tuple[float, ...], float]:
        """(joint targets, gripper width) from an action dict; KeyError names what is missing."""
        missing = [k for k in self.motor_keys if k not in action]
        if missing:
            raise KeyError(f"action lacks {', '.join(missing)}; expected {', '.join(self.motor_keys)}")
        return tuple(float(action[f"{j}.pos"]) for j in self.joints), float(action[GRIPPER_KEY])

    def dataset_features(self, use_video: bool = False) -> dict[str, dict]:
        from ._compat import require_lerobot

        require_lerobot()
        from lerobot.datasets.utils import hw_to_dataset_features

        feats = {**hw_to_dataset_features(self.action_features, "action", use_video=use_video),
                 **hw_to_dataset_features(self.observation_features, "observation", use_video=use_video)}
        if self.env_keys:
            from .features import ENV_KEY, env_feature

            feats[ENV_KEY] = env_feature(self.env_keys)
        return feats
