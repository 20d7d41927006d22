"""A Modbus RTU stand-in for a 2F-85 on a pseudo-terminal: the driver opens
the pty's path with pyserial exactly as it opens ``/dev/ttyUSB0``.

The peer frames requests by the RTU silence rule (t3.5), checks their CRC
(a bad frame gets no answer, as on a real line), answers function 16 at
0x03E8 and function 4 at 0x07D0 (and function 3 on either block), and
answers anything else with a Modbus exception. Fault injection for tests:
corrupt replies, stay silent, break a reply with a long gap, unplug and
replug. ``link`` gives a stable path (a symlink, as udev's
``/dev/serial/by-id``) that survives a replug.

Run one: ``python -m omniact_ur5e.robotiq.peer --link /tmp/robotiq-2f85``
(see ``--help``).
"""

from __future__ import annotations

import argparse
import logging
import os
import select
import signal
import threading
import time
import tty
from collections import deque
from typing import Optional, Sequence

from . import modbus
from .fingers import FingerModel
from .registers import ACTION_REGISTER, REGISTER_COUNT, STATUS_REGISTER, ActionRequest

__all__ = ["ModbusRtuPeer", "main"]

log = logging.getLogger("omniact.ur5e.robotiq.peer")


class ModbusRtuPeer:
    """A Modbus RTU slave serving a :class:`FingerModel` on a pty."""

    def __init__(self, model: FingerModel, *, slave: int = 9, baudrate: int = 115200,
                 link: Optional[str] = None, reply_delay: float = 0.001) -> None:
        self.model, self.slave, self.baudrate = model, slave, baudrate
        self.link = link
        self.reply_delay = reply_delay
        self.gap = modbus.inter_frame_gap(baudrate)
        self.silent = False  # drop every request (a powered-off gripper)
        self.requests = 0  # frames answered or dropped, for tests
        self.frames: deque[bytes] = deque(maxlen=1000)  # the last frames received, as on the wire
        self.bad_frames = 0  # frames with a bad CRC
        self._corrupt = 0
        self._break_gap = 0.0
        self._lock = threading.Lock()
        self._master: Optional[int] = None
        self._slave_fd: Optional[int] = None
        self._tty = ""
        self._stop = threading.Event()
        self._unplug_asked, self._unplugged = threading.Event(), threading.Event()
        self._thread: Optional[threading.Thread] = None

    # -- lifecycle ---------------------------------------------------------
    @property
    def path(self) -> str:
        """What the driver opens: the link if one was asked for, else the pty."""
        return self.link or self._tty

    @property
    def tty(self) -> str:
        """The pty's own device path (changes on every replug)."""
        return self._tty

    def start(self) -> "ModbusRtuPeer":
        self._plug()
        self._stop.clear()
        self._thread = threading.Thread(target=self._serve, name="robotiq-rtu-peer", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        self._unplug()
        if self.link and os.path.islink(self.link):
            os.unlink(self.link)

    def __enter__(self) -> "ModbusRtuPeer":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _plug(self) -> None:
        master, slave_fd = os.openpty()
        tty.setraw(slave_fd)  # no echo, no line editing: bytes pass as they are
        os.set_blocking(master, False)
        with self._lock:
            self._master, self._slave_fd, self._tty = master, slave_fd, os.ttyname(slave_fd)
        if self.link:
            tmp = f"{self.link}.{os.getpid()}.tmp"
            os.symlink(self._tty, tmp)
            os.replace(tmp, self.link)

    def _unplug(self) -> None:
        with self._lock:
            fds, self._master, self._slave_fd = (self._master, self._slave_fd), None, None
        for fd in fds:
            if fd is not None:
                os.close(fd)

    def unplug(self) -> None:
        """Pull the adapter: the pty goes away under the driver."""
        if self._thread is None or not self._thread.is_alive():
            self._unplug()
            return
        # The serving thread closes its own fds, so it never reads a number the OS has handed out again.
        self._unplugged.clear()
        self._unplug_asked.set()
        self._unplugged.wait(2.0)

    def replug(self) -> None:
        """Plug it back: a new pty, the same ``link``."""
        self._plug()

    # -- fault injection ---------------------------------------------------
    def corrupt_replies(self, count: int = 1) -> None:
        """Flip a CRC bit in the next ``count`` replies."""
        self._corrupt = count

    def break_next_reply(self, gap: float) -> None:
        """Pause ``gap`` s in the middle of the next reply (a frame cut in two)."""
        self._break_gap = gap

    # -- serving -----------------------------------------------------------
    def _serve(self) -> None:
        buf = b""
        last = 0.0
        while not self._stop.is_set():
            if self._unplug_asked.is_set():
                self._unplug()
                buf = b""
                self._unplug_asked.clear()
                self._unplugged.set()
            master = self._master
            if master is None:
                time.sleep(0.01)
                buf = b""
                continue
            try:
                ready, _, _ = select.select([master], [], [], self.gap if buf else 0.05)
            except (OSError, ValueError):
                continue  # unplugged while waiting
            if ready:
                try:
                    chunk = os.read(master, 512)
                except BlockingIOError:
                    continue
                except OSError:  # EIO: no one has the pty open just now
                    time.sleep(0.005)
                    continue
                buf += chunk
                last = time.monotonic()
                continue
            if buf and time.monotonic() - last >= self.gap:
                frame, buf = buf, b""
                self._handle(frame)

    def _handle(self, frame: bytes) -> None:
        self.requests += 1
        self.frames.append(frame)
        if not modbus.crc_ok(frame):
            self.bad_frames += 1
            return  # a slave does not answer a corrupt frame
        if frame[0] not in (self.slave, 0):
            return
        reply = self._answer(frame[1:-2])
        if frame[0] == 0 or reply is None or self.silent:
            return  # broadcasts are never answered
        out = modbus.with_crc(bytes((self.slave,)) + reply)
        if self._corrupt:
            self._corrupt -= 1
            out = out[:-1] + bytes((out[-1] ^ 0x01,))
        # the slave's turnaround, then the reply's time on the wire (the pty itself is instant)
        time.sleep(self.reply_delay + len(out) * modbus.char_time(self.baudrate))
        self._send(out)

    def _send(self, out: bytes) -> None:
        master = self._master
        if master is None:
            return
        try:
            if self._break_gap:
                gap, self._break_gap = self._break_gap, 0.0
                os.write(master, out[:4])
                time.sleep(gap)
                out = out[4:]
            os.write(master, out)
        except OSError:
            log.debug("reply lost: the pty was closed")

    def _answer(self, pdu: bytes) -> Optional[bytes]:
        fn = pdu[0] if pdu else 0
        if fn == modbus.WRITE_MULTIPLE_REGISTERS and len(pdu) >= 6:
            addr, count, size = pdu[1] << 8 | pdu[2], pdu[3] << 8 | pdu[4], pdu[5]
            data = pdu[6:]
            if addr != ACTION_REGISTER or not 1 <= count <= REGISTER_COUNT:
                return bytes((fn | 0x80, 2))
            if size != 2 * count or len(data) != size:
                return bytes((fn | 0x80, 3))
            current = self.model.request.to_bytes()
            self.model.write(ActionRequest.from_bytes(data + current[len(data):]))
            return pdu[:5]
        if fn in (modbus.READ_INPUT_REGISTERS, 0x03) and len(pdu) == 5:
            addr, count = pdu[1] << 8 | pdu[2], pdu[3] << 8 | pdu[4]
            if addr == STATUS_REGISTER:
                block = self.model.status().to_bytes()
            elif addr == ACTION_REGISTER:
                block = self.model.request.to_bytes()
            else:
                return bytes((fn | 0x80, 2))
            if not 1 <= count <= REGISTER_COUNT:
                return bytes((fn | 0x80, 3))
            return bytes((fn, 2 * count)) + block[:2 * count]
        return bytes((fn | 0x80, 1))


def main(argv: Optional[Sequence[str]] = None) -> int:
    import json

    p = argparse.ArgumentParser(prog="omniact-robotiq-peer", description=__doc__.split("\n\n")[0])
    p.add_argument("--link", default="/tmp/omniact-robotiq-2f85", help="stable path to the pty (a symlink)")
    p.add_argument("--slave", type=int, default=9)
    p.add_argument("--ack-lag", type=float, default=0.02, help="s before a request takes effect and is echoed")
    p.add_argument("--object-at", type=int, default=None, help="simulated fingers: count where an object stops them")
    p.add_argument("--backend", default="", help="a Gripper driver to serve instead of the simulated fingers, "
                                                 "e.g. sim_mujoco.gripper")
    p.add_argument("--backend-config", default="{}", help="that driver's config as JSON")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    from .peer_device import Robotiq2F85RtuPeer

    stand_in = Robotiq2F85RtuPeer(dict(link=args.link, slave=args.slave, ack_lag=args.ack_lag, backend=args.backend,
                                       backend_config=json.loads(args.backend_config), object_at=args.object_at),
                                  name="robotiq-peer")
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    with stand_in:
        peer = stand_in.peer
        print(f"Robotiq 2F-85 Modbus RTU peer (slave {args.slave}) on {peer.path} ({peer.tty}); "
              f"fingers: {args.backend or 'simulated'}", flush=True)
        try:
            done.wait()
        except KeyboardInterrupt:
            pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
