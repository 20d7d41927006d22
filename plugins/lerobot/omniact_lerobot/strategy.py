"""``lerobot``: ``pick_and_place`` run by a LeRobot policy checkpoint.

Select it in the deployment (it never runs unless named)::

    [settings.skills]
    pick_and_place = "lerobot"

    [settings.lerobot]
    checkpoint = "act_cup_basket"        # a folder, or a checkpoint bundled with omniact-lerobot
    cameras = { front = "front", wrist = "wrist" }   # policy camera -> device ('' = same name)

Each control tick: the observation from the HAL (joints, gripper width,
camera frames), the policy's pre-processor, ``select_action``, the
post-processor, then the HAL commands (joint targets; the gripper only when
its command changes). The cancel token is checked every tick, so a monitor's
halt stops the arm within one tick; the policy is reset per call.

A learned policy cannot tell whether it put the object where it was asked: it
reports success when its rollout ends with the gripper having held and
released something (what the robot's own sensors say), and failure when it
never held anything or ran out of time. Whether the world really changed is
the monitor's job.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Optional

from pydantic import BaseModel, ConfigDict, Field

from omniact_sdk.actions import ResultCode, SkillResult
from omniact_sdk.config import section
from omniact_sdk.errors import MissingExtraError
from omniact_sdk.hal import Arm, Camera, DeviceStateError, Gripper, SafetyLimitError
from omniact_sdk.physical import GraspStrategy, PickAndPlaceParams

from .recorder import observe, task_text

if TYPE_CHECKING:
    from omniact_sdk.skills import SkillContext

    from .checkpoint import LoadedPolicy
    from .pacer import Pacer

__all__ = ["LeRobotGrasp", "LeRobotSettings"]


class LeRobotSettings(BaseModel):
    """``[settings.lerobot]``."""

    model_config = ConfigDict(extra="forbid")

    checkpoint: str = Field(default="", description="checkpoint folder or bundled name")
    cameras: dict[str, str] = Field(default_factory=dict, description="policy camera name -> camera device name")
    max_seconds: float = Field(default=25.0, gt=0, description="give up (TIMEOUT) after this much control time")
    tail_seconds: float = Field(default=1.0, ge=0, description="keep running this long after the release")
    close_below: float = Field(default=0.01, ge=0, description="m: a gripper command under this closes with grip_force")
    open_above: float = Field(default=0.03, ge=0, description="m: once closing, only a command over this opens "
                              "again (a regressed command wavers around the close threshold while it holds)")
    grip_force: float = Field(default=40.0, gt=0, description="N")
    joint_speed: Optional[float] = Field(default=None, gt=0, description="rad/s per move (None: the arm's limit)")
    check_task: bool = Field(default=True, description="refuse instructions the policy was not trained on")


class LeRobotGrasp(GraspStrategy):
    name = "lerobot"
    explicit = True

    def accepts(self, arm: Arm, gripper: Gripper) -> bool:
        return isinstance(arm, Arm) and isinstance(gripper, Gripper)

    def pick_and_place(self, arm: Arm, gripper: Gripper, params: PickAndPlaceParams,
                       ctx: "SkillContext") -> SkillResult:
        from .checkpoint import load_policy
        from .pacer import pacer_for

        cfg = section(ctx.settings, "lerobot", LeRobotSettings)
        try:
            loaded = load_policy(cfg.checkpoint)
        except MissingExtraError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        except LookupError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        task = task_text(params.item_name, params.target)
        if cfg.check_task and loaded.tasks and task not in loaded.tasks:
            return SkillResult.failure(ResultCode.REJECTED, f"the policy {loaded.path.name!r} was trained for "
                                       f"{', '.join(repr(t) for t in loaded.tasks)}, not {task!r}")
        try:
            cameras = self._cameras(ctx, loaded, cfg)
        except LookupError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, str(exc))
        if tuple(arm.joint_names) != loaded.layout.joints:
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"the policy drives joints {loaded.layout.joints}, "
                                       f"arm {arm.name!r} has {tuple(arm.joint_names)}")
        with loaded.lock:
            return _Rollout(loaded, cfg, arm, gripper, cameras, task, params, ctx,
                            pacer_for(arm, loaded.fps)).run()

    @staticmethod
    def _cameras(ctx: "SkillContext", loaded: "LoadedPolicy", cfg: LeRobotSettings) -> dict[str, Camera]:
        found = ctx.devices_of(Camera)
        out: dict[str, Camera] = {}
        for name in loaded.layout.read_cameras:
            dev_name = cfg.cameras.get(name) or name
            cam = found.get(dev_name) or next((c for c in found.values()
                                               if getattr(c.config, "camera", None) == name), None)
            if cam is None:
                raise LookupError(f"the policy needs camera {name!r}: no camera device {dev_name!r} "
                                  f"(set [settings.lerobot] cameras = {{ {name} = \"DEVICE\" }})")
            # detector-only cameras may have any size (its features are fractions of the image)
            h, w = loaded.layout.cameras.get(name, (cam.config.height, cam.config.width))
            if (cam.config.height, cam.config.width) != (h, w):
                raise LookupError(f"camera {cam.name!r} gives {cam.config.height}x{cam.config.width} images, the "
                                  f"policy was trained on {h}x{w}: set its height and width")
            if not cam.is_active:
                raise LookupError(f"camera {cam.name!r} is not active")
            out[name] = cam
        return out


class _Rollout:
    def __init__(self, loaded: "LoadedPolicy", cfg: LeRobotSettings, arm: Arm, gripper: Gripper,
                 cameras: dict[str, Camera], task: str, params: PickAndPlaceParams, ctx: "SkillContext",
                 pacer: "Pacer") -> None:
        self.p, self.cfg, self.arm, self.gripper, self.cameras = loaded, cfg, arm, gripper, cameras
        self.task, self.params, self.ctx, self.pacer = task, params, ctx, pacer
        self.speed = cfg.joint_speed or arm.config.limits.max_joint_speed
        self.ticks = 0
        self.infer_s = 0.0
        self.infer_max_s = 0.0
        self.phase = ""

    def _phase(self, name: str) -> None:
        if name != self.phase:
            self.phase = name
            self.pacer.phase(name, self.params.item_name)

    def _act(self, obs: dict[str, Any]) -> dict[str, float]:
        import torch
        from lerobot.datasets.utils import build_dataset_frame
        from lerobot.utils.control_utils import predict_action

        frame = build_dataset_frame(self.p.ds_features, obs, prefix="observation")
        t0 = time.perf_counter()
        action = predict_action(frame, self.p.policy, torch.device("cpu"), self.p.pre, self.p.post, False,
                                task=self.task, robot_type="omniact")
        took = time.perf_counter() - t0
        self.infer_s += took
        self.infer_max_s = max(self.infer_max_s, took)
        return dict(zip(self.p.layout.motor_keys, (float(v) for v in action.flatten().tolist())))

    def _halt(self) -> None:
        self.arm.stop()
        self.gripper.stop()

    def _data(self, **extra: Any) -> dict[str, Any]:
        return {"strategy": "lerobot", "checkpoint": self.p.path.name, "ticks": self.ticks,
                "infer_ms_per_tick": round(1000 * self.infer_s / max(self.ticks, 1), 2),
                "infer_ms_max": round(1000 * self.infer_max_s, 2), **extra}

    def run(self) -> SkillResult:
        self.p.policy.reset()  # a fresh action queue per episode
        dt = 1.0 / self.p.fps
        max_ticks = int(round(self.cfg.max_seconds / dt))
        tail_ticks = int(round(self.cfg.tail_seconds / dt))
        held = released = False
        released_at = 0
        closing = False
        last_width: Optional[float] = None
        max_width = self.gripper.config.max_width
        with self.pacer.running():
            self._phase("start")
            self.ctx.progress(0.0, "start")
            while self.ticks < max_ticks:
                if self.ctx.cancel.cancelled:
                    self._halt()
                    return SkillResult.failure(ResultCode.CANCELLED, f"pick_and_place of {self.params.item_name} "
                                               f"cancelled: {self.ctx.cancel.reason}", **self._data(phase=self.phase))
                obs = observe(self.p.layout, self.arm, self.gripper, self.cameras)
                joints, width = self.p.layout.split_action(self._act(obs))
                try:
                    self.arm.move_joints(self._clamp(joints), speed=self.speed, wait=False)
                    if width < self.cfg.close_below:
                        if not closing:
                            self.gripper.close(force=self.cfg.grip_force, wait=False)
                            closing, last_width = True, 0.0
                            self._phase("grasp")
                    elif closing and width <= self.cfg.open_above:
                        pass  # keep squeezing: a wavering command is not a release
                    elif last_width is None or abs(width - last_width) > 0.004:
                        self.gripper.move_to(min(max(width, 0.0), max_width), wait=False)
                        closing, last_width = False, width
                except SafetyLimitError as exc:
                    self._halt()
                    return SkillResult.failure(ResultCode.REJECTED, f"the policy asked for an unsafe move: {exc}",
                                               **self._data(phase=self.phase))
                except DeviceStateError as exc:  # the executor's halt deactivated the devices under us
                    code = ResultCode.CANCELLED if self.ctx.cancel.cancelled else ResultCode.FAILED
                    return SkillResult.failure(code, f"the devices were halted: {exc}", **self._data(phase=self.phase))
                self.ticks += 1
                # Held: the fingers stalled on something while this rollout had them closing
                # (a half-way stop of a narrowing move is not a grasp).
                holding = closing and bool(self.gripper.get_state().holding)
                if holding and not held:
                    held, held_at = True, self.ticks
                    self._phase("lift")
                if held and not released and holding and self.ticks - held_at == max(1, int(0.5 / dt)):
                    self._phase("carry")
                if held and not released and not closing:
                    released, released_at = True, self.ticks
                    self._phase("release")
                if released and self.ticks - released_at >= tail_ticks:
                    break
                self.ctx.progress(min(0.95, self.ticks / max_ticks), self.phase)
                if not self.pacer.tick(self.ctx.cancel):
                    continue  # cancelled during the tick: the check at the top halts
        item = self.params.item_name
        if not held:
            self._halt()
            return SkillResult.failure(ResultCode.FAILED, f"the policy never grasped the {item}",
                                       **self._data(phase=self.phase))
        if not released:
            self._halt()
            return SkillResult.failure(ResultCode.TIMEOUT, f"the policy did not release the {item} within "
                                       f"{self.cfg.max_seconds:.0f} s", **self._data(phase=self.phase))
        self.ctx.progress(1.0, "done")
        return SkillResult.success(f"placed the {item} in the {self.params.target} (learned policy)",
                                   **self._data(item=item, target=self.params.target))

    def _clamp(self, joints: tuple[float, ...]) -> tuple[float, ...]:
        # The policy's outputs are continuous: keep them inside the arm's joint range (the workspace is still checked).
        return tuple(min(max(q, lo), hi) for q, (lo, hi) in zip(joints, self.arm.joint_limits))
