"""UR5e driver over ur_rtde (RTDE control + receive interfaces).

Moves are sent asynchronously so that :meth:`stop` (``stopJ``) can interrupt
them from any thread; a blocking move polls the async progress and the safety
state. Every ur_rtde command goes through one lock: ``sendCommand`` has none,
and a ``stopJ`` interleaved with a ``moveJ`` handshake waits forever.

Safety stops: a protective or emergency stop during a move ends it at once
with :class:`DeviceFaultError`; commands are refused with the same error until
:meth:`UR5eArm.recover` has brought the controller back (see its docstring).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any, ClassVar, Optional, Sequence

from pydantic import Field

from omniact_sdk.errors import require
from omniact_sdk.hal import (
    Arm, ArmConfig, ArmState, DeviceConfig, DeviceFaultError, DeviceNotConnectedError, DeviceTimeoutError,
    LifecycleState, Pose,
)

from .kinematics import forward_kinematics
from .net import connect, dashboard_check, port_check, rtde_stream_check

RTDE_PORT = 30004
DASHBOARD_PORT = 29999
SCRIPT_PORT = 30003
# Universal Robots' names, base to tool.
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
SAFETY_MODES = {1: "normal", 2: "reduced", 3: "protective stop", 4: "recovery", 5: "safeguard stop",
                6: "system emergency stop", 7: "robot emergency stop", 8: "violation", 9: "fault"}
ROBOT_MODES = {-1: "no controller", 0: "disconnected", 1: "confirm safety", 2: "booting", 3: "power off",
               4: "power on", 5: "idle", 6: "backdrive", 7: "running"}
RUNNING = 7


class UR5eConfig(ArmConfig):
    host: str = Field(description="IP address or host name of the UR controller")
    frequency: float = Field(default=500.0, gt=0, le=500, description="RTDE frequency in Hz (UR5e: 500)")
    connect_timeout: float = Field(default=5.0, gt=0, description="each connection step fails after this long")
    joint_acceleration: float = Field(default=1.4, gt=0, le=40, description="rad/s^2")
    tcp_acceleration: float = Field(default=1.2, gt=0, le=150, description="m/s^2")
    stop_deceleration: float = Field(default=10.0, gt=0, le=40,
                                     description="rad/s^2 of stop(): firm, an anomaly stop (1 rad/s -> 0.05 rad)")
    move_timeout: float = Field(default=60.0, gt=0, description="a blocking move fails after this long")
    tcp: tuple[float, float, float, float, float, float] = Field(
        default=(0.0,) * 6, description="TCP offset from the flange (x, y, z, rx, ry, rz), sent with setTcp; "
        "the workspace box limits this point. A Robotiq 2F-85: (0, 0, 0.15, 0, 0, 0)")
    payload: float = Field(default=0.0, ge=0, le=5.0, description="kg on the flange, sent with setPayload "
                           "(a 2F-85 is 0.925 kg)")
    payload_cog: tuple[float, float, float] = Field(default=(0.0, 0.0, 0.0), description="m, flange frame")
    recover_timeout: float = Field(default=15.0, gt=0, description="s recover() waits for the controller "
                                   "(a protective stop can be unlocked only 5 s after it happened)")


@dataclass(frozen=True)
class URSafety:
    """What the controller says about its safety, read over RTDE."""

    safety_mode: int
    robot_mode: int
    protective_stopped: bool
    emergency_stopped: bool

    @property
    def normal(self) -> bool:
        return self.safety_mode == 1 and self.robot_mode == RUNNING and not (
            self.protective_stopped or self.emergency_stopped)

    def describe(self) -> str:
        return (f"safety mode {SAFETY_MODES.get(self.safety_mode, self.safety_mode)}, "
                f"robot mode {ROBOT_MODES.get(self.robot_mode, self.robot_mode)}")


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
        self._command_lock = threading.Lock()  # ur_rtde's sendCommand is not thread-safe

    def forward_kinematics(self, joints: Sequence[float]) -> Optional[Pose]:
        # The TCP, not the flange, is what must stay in the workspace (a 2F-85 reaches 15 cm lower).
        return forward_kinematics(joints, self.config.tcp)

    # -- lifecycle -------------------------------------------------------
    def _precheck_rtde(self) -> None:
        cfg = self.config
        # ur_rtde's constructors hold the GIL while they wait, so no thread can time them out:
        # walk each protocol step ourselves, under the timeout, before handing the host over.
        rtde_stream_check(cfg.host, RTDE_PORT, cfg.connect_timeout, f"{self.name} RTDE")

    def _on_configure(self) -> None:
        rtde_receive = require("rtde_receive", distribution="omniact-ur5e", extra="rtde")
        cfg = self.config
        self._precheck_rtde()
        self._receive = connect(lambda: rtde_receive.RTDEReceiveInterface(cfg.host, cfg.frequency),
                                f"{self.name} RTDE receive")

    def _on_activate(self) -> None:
        rtde_control = require("rtde_control", distribution="omniact-ur5e", extra="rtde")
        cfg = self.config
        # RTDEControlInterface opens the dashboard first, then RTDE, then the script port.
        dashboard_check(cfg.host, DASHBOARD_PORT, cfg.connect_timeout, f"{self.name} dashboard")
        self._precheck_rtde()
        port_check(cfg.host, SCRIPT_PORT, cfg.connect_timeout, f"{self.name} script port")
        safety = self.safety()
        if not safety.normal:
            raise DeviceFaultError(f"{self.name}: the controller is not ready ({safety.describe()}); "
                                   "call recover() or fix it on the teach pendant")
        self._control = connect(lambda: rtde_control.RTDEControlInterface(cfg.host, cfg.frequency),
                                f"{self.name} RTDE control")
        self._send_tool()

    def _send_tool(self) -> None:
        cfg = self.config
        with self._command_lock:
            ok = self._control.setTcp(list(cfg.tcp)) and self._control.setPayload(cfg.payload, list(cfg.payload_cog))
        if not ok:
            raise DeviceFaultError(f"{self.name}: the controller refused setTcp/setPayload ({self.safety().describe()})")

    def _on_deactivate(self) -> None:
        if self._control is not None:
            try:
                self._do_stop()
                with self._command_lock:
                    self._control.stopScript()
            finally:
                self._control.disconnect()
                self._control = None

    def _on_cleanup(self) -> None:
        if self._receive is not None:
            self._receive.disconnect()
            self._receive = None

    def _on_error(self, error: Optional[BaseException]) -> None:
        if self._control is not None:
            try:
                self._control.disconnect()
            except Exception:  # noqa: BLE001 - the link may be what failed
                pass
            self._control = None
        self._on_cleanup()

    # -- safety ------------------------------------------------------------
    def safety(self) -> URSafety:
        """Safety mode, robot mode and the stop flags, as the controller reports them."""
        if self._receive is None:
            raise DeviceNotConnectedError(f"{self.name}: not connected; call configure() first")
        r = self._receive
        return URSafety(safety_mode=int(r.getSafetyMode()), robot_mode=int(r.getRobotMode()),
                        protective_stopped=bool(r.isProtectiveStopped()),
                        emergency_stopped=bool(r.isEmergencyStopped()))

    def _settled_safety(self, within: float = 0.5) -> URSafety:
        """The safety state once RTDE has caught up (the receive stream can be a
        cycle behind the control connection that just saw the refusal)."""
        end = time.monotonic() + within
        s = self.safety()
        while s.normal and time.monotonic() < end:
            time.sleep(0.004)
            s = self.safety()
        return s

    def _fault(self, doing: str) -> DeviceFaultError:
        s = self.safety()
        if s.emergency_stopped:
            hint = "release the emergency stop button, then call recover()"
        elif s.protective_stopped:
            hint = "remove the cause, then call recover() (unlocks the protective stop, restarts the control script)"
        else:
            hint = "call recover()"
        return DeviceFaultError(f"{self.name}: {doing} stopped by the controller ({s.describe()}); {hint}")

    def _check_ready(self, doing: str) -> None:
        s = self.safety()
        if not s.normal:
            raise self._fault(doing)
        if self._control is None or not self._control.isProgramRunning():
            raise DeviceFaultError(f"{self.name}: {doing}: the RTDE control script is not running; call recover()")

    def recover(self) -> "UR5eArm":
        """Bring the arm back after a safety stop, or leave the lifecycle's error state.

        - Error state: as every device (disconnect; configure and activate again).
        - Protective stop: close the safety popup, unlock the protective stop
          through the dashboard (UR allows it 5 s after the stop; retried up to
          ``recover_timeout``), restart the control script, send TCP and payload.
        - Emergency stop: once the button is released, power on and release the
          brakes, then as above. Still pressed: DeviceFaultError.

        The arm stays where it stopped; the interrupted move is not resumed.
        """
        if self.state is LifecycleState.ERROR:
            super().recover()
            return self
        if self.state not in (LifecycleState.ACTIVE, LifecycleState.INACTIVE):
            raise DeviceNotConnectedError(f"{self.name}: recover() needs a configured arm")
        cfg = self.config
        dashboard_check(cfg.host, DASHBOARD_PORT, cfg.connect_timeout, f"{self.name} dashboard")
        dashboard_client = require("dashboard_client", distribution="omniact-ur5e", extra="rtde")
        db = connect(lambda: dashboard_client.DashboardClient(cfg.host), f"{self.name} dashboard")
        db.connect()
        try:
            end = time.monotonic() + cfg.recover_timeout
            while True:
                s = self.safety()
                if s.normal:
                    break
                if time.monotonic() > end:
                    raise DeviceFaultError(f"{self.name}: recover() gave up after {cfg.recover_timeout:.0f} s "
                                           f"({s.describe()})")
                if s.emergency_stopped or s.safety_mode in (6, 7):
                    if "emergency" in db.safetystatus().lower():
                        db.powerOn()  # refused while the button is pressed
                    powered = time.monotonic() + 0.5
                    while self.safety().robot_mode < 5 and time.monotonic() < powered:
                        time.sleep(0.01)
                    if self.safety().robot_mode < 5:
                        raise DeviceFaultError(f"{self.name}: emergency stop still active ({self.safety().describe()});"
                                               " release the button, then call recover() again")
                elif s.protective_stopped:
                    db.closeSafetyPopup()
                    try:
                        db.unlockProtectiveStop()
                    except RuntimeError:  # "Cannot unlock protective stop until 5s after occurrence": retry
                        pass
                elif s.robot_mode in (3, 4):
                    db.powerOn()
                elif s.robot_mode == 5:
                    db.brakeRelease()
                time.sleep(0.1)
        finally:
            db.disconnect()
        if self.state is LifecycleState.ACTIVE and self._control is not None:
            with self._command_lock:
                self._control.reuploadScript()
            end = time.monotonic() + cfg.recover_timeout
            while not self._control.isProgramRunning():
                if time.monotonic() > end:
                    raise DeviceFaultError(f"{self.name}: the control script did not restart")
                time.sleep(0.01)
            self._send_tool()
        return self

    # -- driver ------------------------------------------------------------
    def _wait_move(self, doing: str) -> None:
        end = time.monotonic() + self.config.move_timeout
        r, c = self._receive, self._control
        while True:
            if self._stopping.is_set():
                return
            # A safety stop ends the control script; the async progress word then
            # keeps its last value, so check safety before believing it.
            if r.isProtectiveStopped() or r.isEmergencyStopped() or r.getSafetyMode() != 1:
                raise self._fault(doing)
            if not c.isProgramRunning():  # the control connection can see this a cycle before RTDE receive
                if not self._settled_safety().normal:
                    raise self._fault(doing)
                raise DeviceFaultError(f"{self.name}: {doing}: the RTDE control script stopped; call recover()")
            if c.getAsyncOperationProgress() < 0:  # >= 0 while an async move runs
                # The receive side can lag the control script by a few packages (more on a
                # loaded host): done is when the state read back is still too.
                settle = time.monotonic() + 0.5
                while any(abs(v) > 1e-3 for v in r.getActualQd()) and time.monotonic() < settle:
                    time.sleep(0.002)
                return
            if time.monotonic() > end:
                self._do_stop()
                raise DeviceTimeoutError(f"{self.name}: move not finished after {self.config.move_timeout:.0f} s")
            time.sleep(0.002)

    def _send_move(self, doing: str, send: Any) -> None:
        self._check_ready(doing)
        self._stopping.clear()
        with self._command_lock:
            ok = send()
        if not ok:  # ur_rtde returns False when the controller did not take the command
            if self._settled_safety().normal:
                raise DeviceFaultError(f"{self.name}: the controller did not accept {doing}; call recover()")
            raise self._fault(doing)

    def _do_move_joints(self, joints: tuple[float, ...], speed: float, wait: bool) -> None:
        doing = "moveJ"
        self._send_move(doing, lambda: self._control.moveJ(list(joints), speed, self.config.joint_acceleration, True))
        if wait:
            self._wait_move(doing)

    def _do_move_linear(self, pose: Pose, speed: float, wait: bool) -> None:
        doing = "moveL"
        self._send_move(doing, lambda: self._control.moveL(pose.as_list(), speed, self.config.tcp_acceleration, True))
        if wait:
            self._wait_move(doing)

    def _do_stop(self) -> None:
        self._stopping.set()
        if self._control is not None:
            with self._command_lock:
                self._control.stopJ(self.config.stop_deceleration, False)

    def _do_state(self) -> ArmState:
        q = tuple(self._receive.getActualQ())
        tcp = Pose.from_list(self._receive.getActualTCPPose())
        moving = any(abs(v) > 1e-3 for v in self._receive.getActualQd())
        return ArmState(joints=q, tcp_pose=tcp, moving=moving, timestamp=time.monotonic())
