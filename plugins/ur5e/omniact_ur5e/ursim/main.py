"""``omniact-ursim``: run the emulator in this process (it needs one of its
own: ur_rtde's constructors hold the GIL of the process that calls them).

ur_rtde 1.6 connects to fixed ports (RTDE 30004, dashboard 29999, script
30003); only the URCap port is configurable in the gripper driver. To run
several emulators side by side, give each its own loopback address
(``--host 127.0.0.N``: Linux routes all of 127/8 to ``lo``). ``--port-offset``
shifts every port, for clients that let you choose ports."""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import sys
import threading
import time
from typing import Any, Optional

import numpy as np

from .controller import Controller, Options
from .dashboard import DashboardServer
from .rtde_server import RTDEServer
from .script_server import ScriptServer
from .state_table import reader
from .urcap import GripperModel, URCapServer
from .world import KinematicWorld, tcp_of

RTDE, DASHBOARD, PRIMARY, SECONDARY, REALTIME, URCAP = 30004, 29999, 30001, 30002, 30003, 63352
PERIOD = 0.002  # 500 Hz, the e-Series controller's cycle


class Emulator:
    def __init__(self, host: str = "127.0.0.1", port_offset: int = 0, control_port: int = 0,
                 options: Optional[Options] = None, silent: str = "", ack_lag: float = 0.02,
                 activation_time: float = 0.5, world: str = "", seed: int = 0) -> None:
        self.host = host
        self.ctrl = Controller(options)
        self.world = KinematicWorld()
        self.desk: Any = None
        if world == "tabletop":
            from .mujoco_world import MujocoDesk

            self.desk = MujocoDesk(seed)
        self.gripper = GripperModel(ack_lag=ack_lag, activation_time=activation_time, obstacle=self._obstacle,
                                    fingers=self.desk)
        read = reader(self.ctrl)
        self.rtde = RTDEServer(host, RTDE + port_offset, self.ctrl, read, silent_after_version=silent == "rtde")
        self.dashboard = DashboardServer(host, DASHBOARD + port_offset, self.ctrl, silent=silent == "dashboard")
        self.scripts = [ScriptServer(host, p + port_offset, self.ctrl) for p in (PRIMARY, SECONDARY, REALTIME)]
        self.urcap = URCapServer(host, URCAP + port_offset, self.gripper)
        self.control = socket.create_server((host, control_port))
        self.control_port = self.control.getsockname()[1]
        self.ports = {"rtde": RTDE + port_offset, "dashboard": DASHBOARD + port_offset,
                      "script": REALTIME + port_offset, "urcap": URCAP + port_offset, "control": self.control_port}
        self.periods: list[float] = []
        self.running = True
        threading.Thread(target=self._control_accept, daemon=True, name="control").start()

    def _obstacle(self) -> Optional[float]:
        it = self.world.between_fingers(tcp_of(self.ctrl))
        return None if it is None else it.width

    # -- the 500 Hz loop -------------------------------------------------------------
    def run(self) -> None:
        speed = self.ctrl.opt.speed
        next_t = time.monotonic()
        last = next_t
        while self.running:
            now = time.monotonic()
            dt = now - last
            last = now
            self.periods.append(dt)
            if len(self.periods) > 5000:
                del self.periods[:2500]
            sim_dt = min(dt, 4 * PERIOD) * speed
            q_before = self.ctrl.q.copy()
            self.ctrl.step(sim_dt)
            if self.desk is not None:
                with self.ctrl.lock:
                    q_after = self.ctrl.q.copy()
                self.desk.step(q_before, q_after, sim_dt)
                if self.desk.collision and self.ctrl.safety_mode == 1:
                    self.ctrl.protective_stop(self.desk.collision)
                    with self.ctrl.lock:  # the controller holds where the arm really is
                        self.ctrl.q = self.desk.actual_q()
                        self.ctrl.motion = None
                        self.ctrl.qd[:] = 0
            with self.gripper.lock:
                self.gripper.tick(now, sim_dt)
                opening = self.gripper.regs["PRE"] < self.gripper.pos - 0.5 and self.gripper.regs["GTO"] == 1
                self.world.update(tcp_of(self.ctrl), self.gripper.holding(), opening)
            self.rtde.push(now)
            next_t += PERIOD
            delay = next_t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_t = time.monotonic()  # late: do not try to catch up with a burst

    def loop_stats(self) -> dict[str, float]:
        p = self.periods[-2000:][1:]
        if len(p) < 10:
            return {}
        return {"rate_hz": 1.0 / statistics.fmean(p), "period_ms_p50": statistics.median(p) * 1e3,
                "period_ms_p99": sorted(p)[int(len(p) * 0.99)] * 1e3, "jitter_ms_std": statistics.pstdev(p) * 1e3}

    # -- test control channel (JSON lines) -----------------------------------------
    def _control_accept(self) -> None:
        while True:
            try:
                sock, _ = self.control.accept()
            except OSError:
                return
            threading.Thread(target=self._control_serve, args=(sock,), daemon=True).start()

    def _control_serve(self, sock: socket.socket) -> None:
        with sock:
            try:
                for raw in sock.makefile("rb"):
                    try:
                        reply = self.command(json.loads(raw))
                    except Exception as exc:  # noqa: BLE001 - the error goes back to the caller
                        reply = {"error": f"{type(exc).__name__}: {exc}"}
                    sock.sendall(json.dumps(reply).encode() + b"\n")
            except OSError:
                return

    def command(self, msg: dict[str, Any]) -> dict[str, Any]:
        c = self.ctrl
        op = msg.get("op")
        if op == "state":
            out = c.snapshot()
            with self.gripper.lock:
                out["gripper"] = dict(self.gripper.regs, width=self.gripper.width())
            out["items"] = self.desk.items() if self.desk is not None else self.world.snapshot()
            if self.desk is not None:
                out["tracking_error"] = self.desk.tracking_error
            out["loop"] = self.loop_stats()
            return out
        if op == "protective_stop":
            c.protective_stop(msg.get("reason", "C153: collision detected (test)"))
        elif op == "estop":
            c.emergency_stop()
        elif op == "release_estop":
            c.release_estop()
        elif op == "set_q":
            with c.lock:
                c.q = np.array(msg["q"], dtype=float)
                c.motion = None
        elif op == "add_item":
            with c.lock:
                self.world.add(msg["name"], *msg["position"], width=msg.get("width", 0.04))
        elif op == "gripper_fault":
            with self.gripper.lock:
                self.gripper.regs["FLT"] = int(msg["code"])
                self.gripper.regs["GTO"] = 0
        elif op == "options":
            with c.lock:
                for k, v in msg.get("values", {}).items():
                    setattr(c.opt, k, v)
        else:
            return {"error": f"unknown op {op!r}"}
        return {"ok": True}

    def close(self) -> None:
        self.running = False
        for s in (self.rtde, self.dashboard, self.urcap, *self.scripts):
            s.close()
        self.control.close()
        if self.desk is not None:
            self.desk.close()


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="omniact-ursim", description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1", help="address to bind (use 127.0.0.N aliases for several)")
    ap.add_argument("--port-offset", type=int, default=0, help="added to every standard port (ur_rtde needs 0)")
    ap.add_argument("--control-port", type=int, default=0, help="JSON-lines test control port (0: any free)")
    ap.add_argument("--unlock-delay", type=float, default=5.0, help="s before a protective stop can be unlocked")
    ap.add_argument("--floor-z", type=float, default=None, help="TCP below this z is a collision (protective stop)")
    ap.add_argument("--ack-lag", type=float, default=0.02, help="s before the gripper echoes a new position (PRE)")
    ap.add_argument("--activation-time", type=float, default=0.5, help="s the gripper takes to activate")
    ap.add_argument("--world", choices=("", "tabletop"), default="",
                    help="tabletop: the MuJoCo desk of sim_mujoco (collisions, physical fingers and objects)")
    ap.add_argument("--seed", type=int, default=0, help="scene seed of --world")
    ap.add_argument("--silent", choices=("", "rtde", "dashboard"), default="",
                    help="fault mode: this server accepts (RTDE: answers the version) and then never answers")
    args = ap.parse_args(argv)
    emu = Emulator(args.host, args.port_offset, args.control_port,
                   Options(unlock_delay=args.unlock_delay, floor_z=args.floor_z), silent=args.silent,
                   ack_lag=args.ack_lag, activation_time=args.activation_time, world=args.world, seed=args.seed)
    # One line a launcher waits for: where everything listens.
    print("URSIM READY " + json.dumps({"host": args.host, **emu.ports}), flush=True)
    threading.Thread(target=_exit_on_stdin_close, args=(emu,), daemon=True).start()
    try:
        emu.run()
    except KeyboardInterrupt:
        pass
    finally:
        emu.close()
    return 0


def _exit_on_stdin_close(emu: Emulator) -> None:
    # A launcher that dies takes the emulator with it (its stdin pipe closes).
    if sys.stdin is None or sys.stdin.isatty():
        return
    try:
        while sys.stdin.buffer.read(1024):
            pass
    except (OSError, ValueError):
        return
    emu.running = False


if __name__ == "__main__":
    raise SystemExit(main())
