"""The emulated controller: robot and safety state, the registers RTDE reads
and writes, the motion being executed, and the program: ur_rtde's control
script, whose command loop :mod:`.control_script` re-implements, runs when
that script arrives on a script port.

``output_int_register_2`` is the async progress word:
``op_id << 24 | write_count << 16 | running << 15 | progress``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

from . import control_script
from . import motion as mo
from .codes import DONE, READY

# robot mode, safety mode, runtime state (UR's RTDE guide)
ROBOT_MODE = {-1: "NO_CONTROLLER", 0: "DISCONNECTED", 1: "CONFIRM_SAFETY", 2: "BOOTING", 3: "POWER_OFF",
              4: "POWER_ON", 5: "IDLE", 6: "BACKDRIVE", 7: "RUNNING", 8: "UPDATING_FIRMWARE"}
POWER_OFF, IDLE, RUNNING = 3, 5, 7
SAFETY_MODE = {1: "NORMAL", 2: "REDUCED", 3: "PROTECTIVE_STOP", 4: "RECOVERY", 5: "SAFEGUARD_STOP",
               6: "SYSTEM_EMERGENCY_STOP", 7: "ROBOT_EMERGENCY_STOP", 8: "VIOLATION", 9: "FAULT"}
NORMAL, PROTECTIVE, ROBOT_ESTOP = 1, 3, 7
STOPPED, PLAYING = 1, 2
# a protective stop is a category-2 stop: the controller brakes hard along the path
PROTECTIVE_DECEL = 15.0  # rad/s^2


@dataclass
class Options:
    unlock_delay: float = 5.0  # UR: a protective stop can be unlocked 5 s after it happened
    floor_z: Optional[float] = None  # TCP below this height (base frame) is a collision
    speed: float = 1.0  # simulated seconds per wall second (kinematic mode may run faster)


@dataclass
class Counters:
    commands: dict = field(default_factory=dict)
    protective_stops: int = 0
    scripts: int = 0


class Controller:
    """All state behind one lock; the servers and the 500 Hz loop call in."""

    def __init__(self, options: Optional[Options] = None,
                 home: tuple[float, ...] = (0.0, -1.9, 1.9, -1.571, -1.571, 0.0)) -> None:
        self.opt = options or Options()
        self.lock = threading.RLock()
        self.q = np.array(home, dtype=float)
        self.qd = np.zeros(6)
        self.tcp = np.eye(4)  # flange -> TCP (setTcp)
        self.payload = 0.0
        self.payload_cog = (0.0, 0.0, 0.0)
        self.robot_mode = RUNNING
        self.safety_mode = NORMAL
        self.estop_pressed = False
        self.stopped_at = 0.0  # monotonic time of the last protective stop
        self.stop_reason = ""
        self.motion: Optional[mo.Motion] = None
        self.in_int = [0] * 48
        self.in_double = [0.0] * 48
        self.out_int = [0] * 48
        self.out_double = [0.0] * 48
        self.script_running = False
        self.program_name = "<unnamed>"
        self.executing = False
        self.pending_done: Optional[str] = None  # a synchronous move signals "done" when it ends
        self.async_move = False
        self.wr_count = 0
        self.op_id = 0
        self.speed_slider = 1.0
        self.started = time.monotonic()
        self.counters = Counters()
        self.log: list[str] = []
        self.on_tick: list[Callable[[float], None]] = []

    # -- status words ------------------------------------------------------
    def robot_status_bits(self) -> int:
        power = self.robot_mode >= 4
        return (1 if power else 0) | (2 if self.script_running else 0)

    def safety_status_bits(self) -> int:
        bits = 0
        if self.safety_mode == NORMAL:
            bits |= 1
        if self.safety_mode == PROTECTIVE:
            bits |= 1 << 2
        if self.safety_mode == ROBOT_ESTOP:
            bits |= (1 << 6) | (1 << 7)
        if self.safety_mode != NORMAL:
            bits |= 1 << 10  # stopped due to safety
        return bits

    def runtime_state(self) -> int:
        return PLAYING if self.script_running else STOPPED

    def tcp_pose(self) -> np.ndarray:
        return mo.matrix_to_pose(mo.tcp_matrix(self.q, self.tcp))

    def flange_pose(self) -> np.ndarray:
        return mo.matrix_to_pose(mo.frames(self.q)[-1])

    # -- async progress word -------------------------------------------------
    def _async(self, value: int) -> None:
        self.wr_count = (self.wr_count + 1) % 128
        if value == 0:
            self.op_id = (self.op_id + 1) % 128
        word = self.wr_count * 65536 + self.op_id * 16777216
        if value >= 0:
            word += min(value, 32767) + 32768
        self.out_int[2] = word

    # -- program -------------------------------------------------------------
    def run_program(self, text: str) -> None:
        """A program arrived on a script port. Only ur_rtde's control script is
        interpreted; any other program ends at once (logged)."""
        with self.lock:
            self.counters.scripts += 1
            if "rtde_control" not in text and "HEADER_BEGIN" not in text:
                self.log.append(f"program ignored: {text.strip().splitlines()[0][:60] if text.strip() else ''}")
                return
            if self.robot_mode != RUNNING or self.safety_mode != NORMAL:
                self.log.append("program not started: robot not running or not in normal safety mode")
                return
            self.program_name = "rtde_control"
            self._stop_motion(hard=True)
            self.script_running = True
            self.executing = False
            self.pending_done = None
            self._async(-1)  # reset_async_progress()
            self.out_int[0] = READY

    def stop_program(self, why: str) -> None:
        with self.lock:
            if self.script_running:
                self.log.append(f"program stopped: {why}")
            self.script_running = False
            self.executing = False
            self.pending_done = None

    # -- safety ----------------------------------------------------------------
    def protective_stop(self, reason: str) -> None:
        with self.lock:
            if self.safety_mode != NORMAL:
                return
            self.counters.protective_stops += 1
            self.safety_mode = PROTECTIVE
            self.stopped_at = time.monotonic()
            self.stop_reason = reason
            self.log.append(f"protective stop: {reason}")
            self._brake(PROTECTIVE_DECEL)
            self.stop_program("protective stop")

    def emergency_stop(self) -> None:
        with self.lock:
            self.estop_pressed = True
            self.safety_mode = ROBOT_ESTOP
            self.stop_reason = "emergency stop button"
            self._brake(PROTECTIVE_DECEL * 2)
            self.stop_program("emergency stop")
            self.robot_mode = POWER_OFF

    def release_estop(self) -> None:
        with self.lock:
            self.estop_pressed = False

    def unlock_protective_stop(self) -> str:
        with self.lock:
            if self.safety_mode != PROTECTIVE:
                return "Cannot unlock protective stop, robot is not protective stopped" if self.safety_mode == NORMAL \
                    else f"Cannot unlock protective stop, safety mode is {SAFETY_MODE[self.safety_mode]}"
            if time.monotonic() - self.stopped_at < self.opt.unlock_delay:
                return (f"Cannot unlock protective stop until {self.opt.unlock_delay:g}s after occurrence. "
                        "Always inspect cause of protective stop before unlocking")
            self.safety_mode = NORMAL
            return "Protective stop releasing"

    def close_safety_popup(self) -> str:
        return "closing safety popup"

    def power_on(self) -> str:
        with self.lock:
            if self.estop_pressed:
                return "Cannot power on: emergency stop is active"
            if self.safety_mode == ROBOT_ESTOP:
                self.safety_mode = NORMAL
            if self.robot_mode < IDLE:
                self.robot_mode = IDLE
            return "Powering on"

    def power_off(self) -> str:
        with self.lock:
            self._brake(PROTECTIVE_DECEL)
            self.stop_program("power off")
            self.robot_mode = POWER_OFF
            return "Powering off"

    def brake_release(self) -> str:
        with self.lock:
            if self.robot_mode == IDLE:
                self.robot_mode = RUNNING
            return "Brake releasing"

    # -- motions -----------------------------------------------------------------
    def _stop_motion(self, hard: bool = False) -> None:
        if hard:
            self.motion = None
            self.qd[:] = 0

    def _brake(self, decel: float, linear: bool = False) -> None:
        speed = float(np.max(np.abs(self.qd)))
        if speed < 1e-9:
            self.motion = None
            self.qd[:] = 0
            return
        self.motion = mo.Motion("stop", self.q.copy(), velocity=self.qd.copy(), stop_time=speed / decel,
                                linear_stop=linear)

    def _finish_move(self) -> None:
        if self.async_move:
            self._async(-1)
            self.async_move = False
        if self.pending_done:
            self.pending_done = None
            self.out_int[0] = DONE

    def step(self, dt: float) -> None:
        """Advance the arm by ``dt`` simulated seconds and run one script cycle."""
        with self.lock:
            control_script.cycle(self)
            self._advance(dt)
            for hook in self.on_tick:
                hook(dt)

    def _advance(self, dt: float) -> None:
        m = self.motion
        before = self.q.copy()
        if m is not None:
            m.t += dt
            if m.kind == "movej":
                s, done = mo.progress(m.t, m.distance, m.v, m.a)
                f = 1.0 if m.distance <= 0 else s / m.distance
                self.q = m.start_q + f * (m.target_q - m.start_q)
                m.done = done
            elif m.kind == "movel":
                s, done = mo.progress(m.t, m.distance, m.v, m.a)
                f = 1.0 if m.distance <= 0 else s / m.distance
                goal = mo.interpolate_pose(m.start_pose, m.target_pose, f)
                q, err = mo.ik_step(self.q, goal, self.tcp)
                if err > 1e-3:
                    self.log.append(f"movel: no inverse kinematics solution near {goal[:3, 3]}")
                    self.protective_stop("C204: inverse kinematics failed along the linear path")
                    return
                self.q = q
                m.done = done
            elif m.kind in ("speedj", "speedl"):
                cur = self.qd.copy()
                if m.kind == "speedj":
                    want = m.velocity
                else:
                    j, _ = mo.jacobian(self.q, self.tcp)
                    want = np.linalg.solve(j.T @ j + 1e-6 * np.eye(6), j.T @ m.velocity)
                delta = want - cur
                lim = m.a * dt
                n = float(np.max(np.abs(delta)))
                if n > lim:
                    delta *= lim / n
                self.q = self.q + (cur + delta) * dt
                if m.duration > 0 and m.t >= m.duration:
                    self._brake(m.a)
            elif m.kind == "servoj":
                err = m.target_q - self.q
                step = np.clip(err, -mo.SPEED_LIMIT * dt, mo.SPEED_LIMIT * dt)
                self.q = self.q + step
            elif m.kind == "stop":
                f = 0.0 if m.stop_time <= 0 else max(0.0, 1.0 - m.t / m.stop_time)
                self.q = self.q + m.velocity * f * dt
                if f <= 0:
                    m.done = True
        self.qd = (self.q - before) / dt if dt > 0 else np.zeros(6)
        if m is not None and m.done and self.motion is m:
            self.motion = None
            self.qd[:] = 0
            self._finish_move()
        self._check_limits()

    def _check_limits(self) -> None:
        if self.safety_mode != NORMAL:
            return
        lo, hi = mo.JOINT_LIMITS[:, 0], mo.JOINT_LIMITS[:, 1]
        if np.any(self.q < lo) or np.any(self.q > hi):
            self.q = np.clip(self.q, lo, hi)
            self.protective_stop("C154: joint position limit violated")
            return
        if self.opt.floor_z is not None and self.tcp_pose()[2] < self.opt.floor_z:
            self.protective_stop(f"C153: collision, the TCP touched the surface at z={self.opt.floor_z:g}")

    # -- snapshot for the control channel ----------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        with self.lock:
            return {
                "q": self.q.tolist(), "qd": self.qd.tolist(), "tcp_pose": self.tcp_pose().tolist(),
                "tcp_offset": mo.matrix_to_pose(self.tcp).tolist(), "payload": self.payload,
                "payload_cog": list(self.payload_cog),
                "robot_mode": self.robot_mode, "safety_mode": self.safety_mode, "script_running": self.script_running,
                "stop_reason": self.stop_reason, "moving": self.motion is not None,
                "commands": {str(k): v for k, v in self.counters.commands.items()},
                "protective_stops": self.counters.protective_stops, "scripts": self.counters.scripts,
                "log": self.log[-20:],
            }
