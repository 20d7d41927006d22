"""Dashboard server (port 29999): one command a line, one answer a line, in
the words of PolyScope 5 (ur_rtde's ``src/dashboard_client.cpp`` parses them)."""

from __future__ import annotations

import socket
from typing import Callable

from .controller import ROBOT_MODE, SAFETY_MODE, Controller
from .listener import ThreadedListener

POLYSCOPE = "URSoftware 5.11.1.108318 (Mar 22 2021)"
SERIAL = "20205500001"


def answer(ctrl: Controller, line: str, on_quit: Callable[[], None]) -> str:
    cmd = line.strip()
    low = cmd.lower()
    if low == "polyscopeversion":
        return POLYSCOPE
    if low == "get serial number":
        return SERIAL
    if low == "get robot model":
        return "UR5"
    if low == "is in remote control":
        return "true"
    if low == "robotmode":
        return f"Robotmode: {ROBOT_MODE[ctrl.robot_mode]}"
    if low == "safetymode":
        return f"Safetymode: {SAFETY_MODE[ctrl.safety_mode]}"
    if low == "safetystatus":
        return f"Safetystatus: {SAFETY_MODE[ctrl.safety_mode]}"
    if low == "unlock protective stop":
        return ctrl.unlock_protective_stop()
    if low == "close safety popup":
        return ctrl.close_safety_popup()
    if low == "power on":
        return ctrl.power_on()
    if low == "power off":
        return ctrl.power_off()
    if low == "brake release":
        return ctrl.brake_release()
    if low == "restart safety":
        with ctrl.lock:
            if ctrl.estop_pressed:
                return "Cannot restart safety: emergency stop is active"
            ctrl.safety_mode = 1
            ctrl.robot_mode = 3
        return "Restarting safety"
    if low == "play":
        return "Failed to execute: play" if ctrl.program_name == "<unnamed>" else "Starting program"
    if low == "stop":
        ctrl.stop_program("dashboard stop")
        return "Stopped"
    if low == "pause":
        return "Pausing program"
    if low == "programstate":
        state = "PLAYING" if ctrl.script_running else "STOPPED"
        return f"{state} {ctrl.program_name}"
    if low == "running":
        return f"Program running: {'true' if ctrl.script_running else 'false'}"
    if low == "get loaded program":
        return "No program loaded" if ctrl.program_name == "<unnamed>" else f"Loaded program: {ctrl.program_name}"
    if low.startswith("popup "):
        return "showing popup"
    if low == "close popup":
        return "closing popup"
    if low == "isprogramsaved":
        return f"true {ctrl.program_name}"
    if low == "get operational mode":
        return "NONE"
    if low == "quit":
        on_quit()
        return "Disconnected"
    return f"could not understand: '{cmd}'"


class DashboardServer(ThreadedListener):
    def __init__(self, host: str, port: int, ctrl: Controller, silent: bool = False) -> None:
        self.ctrl = ctrl
        self.silent = silent  # accept and never speak: what a hung controller looks like
        super().__init__(host, port, "dashboard")


    def _serve(self, sock: socket.socket) -> None:
        open_ = [True]
        with sock:
            try:
                if self.silent:
                    while sock.recv(1024):
                        pass
                    return
                sock.sendall(b"Connected: Universal Robots Dashboard Server\n")
                f = sock.makefile("rb")
                for raw in f:
                    reply = answer(self.ctrl, raw.decode("utf-8", "replace"), lambda: open_.__setitem__(0, False))
                    sock.sendall(reply.encode() + b"\n")
                    if not open_[0]:
                        return
            except OSError:
                return

