"""UR5e driver over ur_rtde (RTDE control + receive interfaces).

Moves are sent asynchronously so that :meth:`stop` (``stopJ``/``stopL``) can
interrupt them from any thread; a blocking move polls the async progress.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any, ClassVar, Optional, Sequence

from pydantic import Field

from omniact_sdk.errors import require
from omniact_sdk.hal import Arm, ArmConfig, ArmState, DeviceConfig, DeviceTimeoutError, Pose

from .kinematics import forward_kinematics
from .net import connect, rtde_handshake

RTDE_PORT = 30004
# Universal Robots' names, base to tool.
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")


class UR5eConfig(ArmConfig):
    host: str = Field(description="IP address or host name of the UR controller")
    frequency: float = Field(default=500.0, gt=0, le=500, description="RTDE frequency in Hz (UR5e: 500)")
    connect_timeout: float = Field(default=5.0, gt=0)
    joint_acceleration: float = Field(default=1.4, gt=0, le=40, description="rad/s^2")
    tcp_acceleration: float = Field(default=1.2, gt=0, le=150, description="m/s^2")
    move_timeout: float = Field(default=60.0, gt=0, description="a blocking move fails after this long")


class UR5eArm(Arm):
    """Universal Robots UR5e through ur_rtde (``pip install 'omniact-ur5e[rtde]'``)."""

    kind: ClassVar[str] = "arm"
    Config: ClassVar[type[DeviceConfig]] = UR5eConfig
    joint_names: ClassVar[tuple[str, ...]] = JOINT_NAMES
    # UR5e: every joint turns +-360 degrees.
    native_joint_limits: ClassVar[tuple[tuple[float, float], ...]] = ((-2 * math.pi, 2 * math.pi),) * 6
    config: UR5eConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._control: Any = None
        self._receive: Any = None
        self._stopping = threading.Event()

    def forward_kinematics(self, joints: Sequence[float]) -> Optional[Pose]:
        return forward_kinematics(joints)

    # -- lifecycle -------------------------------------------------------
    def _on_configure(self) -> None:
        rtde_receive = require("rtde_receive", distribution="omniact-ur5e", extra="rtde")
        cfg = self.config
        rtde_handshake(cfg.host, RTDE_PORT, cfg.connect_timeout, self.name)
        self._receive = connect(lambda: rtde_receive.RTDEReceiveInterface(cfg.host, cfg.frequency),
                                f"{self.name} RTDE receive")

    def _on_activate(self) -> None:
        rtde_control = require("rtde_control", distribution="omniact-ur5e", extra="rtde")
        cfg = self.config
        rtde_handshake(cfg.host, RTDE_PORT, cfg.connect_timeout, self.name)
        self._control = connect(lambda: rtde_control.RTDEControlInterface(cfg.host, cfg.frequency),
                                f"{self.name} RTDE control")

    def _on_deactivate(self) -> None:
        if self._control is not None:
            self._do_stop()
            self._control.stopScript()
            self._control.disconnect()
            self._control = None

    def _on_cleanup(self) -> None:
        if self._receive is not None:
            self._receive.disconnect()
            self._receive = None

    # -- driver ------------------------------------------------------------
    def _wait_move(self) -> None:
        end = time.monotonic() + self.config.move_timeout
        # getAsyncOperationProgress() is >= 0 while an async move runs.
        while self._control.getAsyncOperationProgress() >= 0:
            if self._stopping.is_set():
                return
            if time.monotonic() > end:
                self._do_stop()
                raise DeviceTimeoutError(f"{self.name}: move not finished after {self.config.move_timeout:.0f} s")
            time.sleep(0.004)

    def _do_move_joints(self, joints: tuple[float, ...], speed: float, wait: bool) -> None:
        self._stopping.clear()
        self._control.moveJ(list(joints), speed, self.config.joint_acceleration, True)
        if wait:
            self._wait_move()

    def _do_move_linear(self, pose: Pose, speed: float, wait: bool) -> None:
        self._stopping.clear()
        self._control.moveL(pose.as_list(), speed, self.config.tcp_acceleration, True)
        if wait:
            self._wait_move()

    def _do_stop(self) -> None:
        self._stopping.set()
        if self._control is not None:
            self._control.stopJ(2.0, False)

    def _do_state(self) -> ArmState:
        q = tuple(self._receive.getActualQ())
        tcp = Pose.from_list(self._receive.getActualTCPPose())
        moving = any(abs(v) > 1e-3 for v in self._receive.getActualQd())
        return ArmState(joints=q, tcp_pose=tcp, moving=moving, timestamp=time.monotonic())
