"""ur_rtde's control script (``scripts/rtde_control.script``) re-implemented:
its main loop reads the command code from ``input_int_register_0`` each cycle,
answers "ready" (1) or "done" (2) on ``output_int_register_0``, takes the
arguments from the input double registers (targets in 0-5, speed 6,
acceleration 7) and ``input_int_register_1`` (asynchronous), and keeps the
async progress word in ``output_int_register_2``."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import motion as mo
from .codes import (
    DONE, MOVEJ, MOVEL, NO_CMD, PROTECTIVE_STOP, READY, REALTIME, SERVO_STOP, SERVOJ, SET_PAYLOAD, SET_TCP,
    SPEED_STOP, SPEEDJ, SPEEDL, STOP_SCRIPT, STOPJ, STOPL,
)

if TYPE_CHECKING:
    from .controller import Controller


def cycle(c: "Controller") -> None:
    """One cycle of the script's main loop (the controller calls it every 2 ms)."""
    if not c.script_running:
        return
    cmd = c.in_int[0]
    if cmd == NO_CMD:
        if c.pending_done is None:
            c.executing = False
            c.out_int[0] = READY
        return
    if cmd in REALTIME:
        _process(c, cmd)
        c.out_int[0] = READY
        return
    if not c.executing:
        c.executing = True
        c.out_int[0] = 0
        c.counters.commands[cmd] = c.counters.commands.get(cmd, 0) + 1
        _process(c, cmd)


def _f(c: "Controller", i: int) -> float:
    return float(c.in_double[i])


def _vec(c: "Controller", start: int) -> np.ndarray:
    return np.array(c.in_double[start:start + 6], dtype=float)


def _done(c: "Controller") -> None:
    c.out_int[0] = DONE


def _process(c: "Controller", cmd: int) -> None:
    if cmd in (MOVEJ, MOVEL):
        target, v, a, asynchronous = _vec(c, 0), _f(c, 6), _f(c, 7), c.in_int[1] == 1
        if c.async_move and c.motion is not None:
            c._async(-1)  # stop_async_move(): the old move ends unfinished
        if cmd == MOVEJ:
            c.motion = mo.plan_movej(c.q, target, v, a)
        else:
            c.motion = mo.plan_movel(c.q, c.tcp, target, v, a)
        if asynchronous:
            c.async_move = True
            c._async(0)
            _done(c)
        else:
            c.async_move = False
            c.pending_done = "move"
    elif cmd in (SPEEDJ, SPEEDL):
        c.motion = mo.Motion("speedj" if cmd == SPEEDJ else "speedl", c.q.copy(), velocity=_vec(c, 0),
                                a=max(_f(c, 6), 1e-3), duration=_f(c, 7))
    elif cmd == SERVOJ:
        if c.motion is None or c.motion.kind != "servoj":
            c.motion = mo.Motion("servoj", c.q.copy())
        c.motion.target_q = _vec(c, 0)
    elif cmd in (SPEED_STOP, SERVO_STOP):
        c._brake(max(_f(c, 0), 1e-3))
        _done(c)
    elif cmd in (STOPJ, STOPL):
        decel, asynchronous = max(_f(c, 0), 1e-3), c.in_int[1] == 1
        if c.async_move:
            c._async(-1)
            c.async_move = False
        c.pending_done = None
        c._brake(decel, linear=cmd == STOPL)
        if asynchronous or c.motion is None:
            _done(c)
        else:
            c.pending_done = "stop"
    elif cmd == SET_TCP:
        c.tcp = mo.pose_to_matrix(_vec(c, 0))
        _done(c)
    elif cmd == SET_PAYLOAD:
        c.payload = _f(c, 0)
        c.payload_cog = (_f(c, 1), _f(c, 2), _f(c, 3))
        _done(c)
    elif cmd == PROTECTIVE_STOP:
        c.protective_stop("C154: triggered by the program (protective_stop())")
    elif cmd == STOP_SCRIPT:
        c._brake(mo.SPEED_LIMIT * 4)
        c.stop_program("stop script command")
    else:
        c.log.append(f"command {cmd} is not emulated; answered done")
        _done(c)
