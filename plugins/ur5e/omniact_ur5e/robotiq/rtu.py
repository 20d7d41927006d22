"""Modbus RTU over a serial port (pyserial): the 2F-85's own RS-485 link
through its USB adapter, 115200 8N1, slave 9. One request at a time, each
reply CRC-checked; a bad or missing reply is retried, a vanished port is
reopened on the next request (the adapter was unplugged and plugged back)."""

from __future__ import annotations

import threading
import time
from typing import Any, Callable, Optional

from omniact_sdk.errors import MissingExtraError
from omniact_sdk.hal import DeviceNotConnectedError, DeviceTimeoutError

from . import modbus
from .registers import ACTION_REGISTER, REGISTER_COUNT, STATUS_REGISTER, ActionRequest, Status

__all__ = ["RtuTransport"]

try:  # a vanished tty fails in termios calls too, whose error is no OSError
    import termios

    _LINK_ERRORS: tuple[type[BaseException], ...] = (OSError, termios.error)
except ImportError:  # Windows
    _LINK_ERRORS = (OSError,)


def open_serial(port: str, baudrate: int, read_timeout: float) -> Any:
    """An 8N1 pyserial port whose reads return after ``read_timeout`` s of silence at most."""
    try:
        import serial
    except ImportError:
        raise MissingExtraError("pyserial", "omniact-ur5e", "rtu") from None
    try:
        return serial.Serial(port, baudrate=baudrate, bytesize=serial.EIGHTBITS, parity=serial.PARITY_NONE,
                             stopbits=serial.STOPBITS_ONE, timeout=read_timeout, exclusive=True)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise DeviceNotConnectedError(f"Robotiq serial port {port}: {exc}; check the USB-RS485 adapter is plugged "
                                      "in and that no other program holds the port") from None


class RtuTransport:
    """The Robotiq registers over Modbus RTU; thread-safe."""

    def __init__(self, port: str, *, slave: int = 9, baudrate: int = 115200, timeout: float = 0.2,
                 retries: int = 2, inter_byte_timeout: Optional[float] = None,
                 opener: Callable[..., Any] = open_serial) -> None:
        self.port, self.slave, self.baudrate = port, slave, baudrate
        self.timeout, self.retries = timeout, retries
        self.gap = modbus.inter_frame_gap(baudrate)
        # t1.5 is 0.75 ms at 115200, but USB adapters deliver bytes in packets a
        # few ms apart, so a frame is only cut when the line stays quiet longer.
        self.inter_byte_timeout = inter_byte_timeout if inter_byte_timeout is not None else max(0.02, 8 * self.gap)
        self._opener = opener
        self._lock = threading.Lock()
        self._serial: Any = None
        self._last_activity = 0.0
        self._open()

    def _where(self) -> str:
        return f"Robotiq on {self.port} (slave {self.slave}, {self.baudrate} 8N1)"

    def _open(self) -> None:
        # The port's own timeout is the inter-character one; the reply timeout is counted here.
        self._serial = self._opener(self.port, self.baudrate, self.inter_byte_timeout)

    def _drop(self, why: str) -> DeviceNotConnectedError:
        self._close_port()
        return DeviceNotConnectedError(f"{self._where()}: {why}; the port is reopened on the next request")

    def _close_port(self) -> None:
        if self._serial is not None:
            try:
                self._serial.close()
            except Exception:  # a vanished device can fail to close; it is gone either way
                pass
            self._serial = None

    def _transact(self, request: bytes, reply_length: int, what: str) -> bytes:
        with self._lock:
            if self._serial is None:
                self._open()
            problems: list[str] = []
            try:
                for _ in range(self.retries + 1):
                    reply = self._exchange(request, reply_length)
                    if not reply:
                        problems.append("no reply")
                        continue
                    if len(reply) >= 5 and reply[1] == request[1] | 0x80 and modbus.crc_ok(reply[:5]):
                        return reply  # an exception answer: not worth a retry, the parser names it
                    if not modbus.crc_ok(reply):
                        problems.append(f"bad CRC in {reply.hex(' ')}")
                    elif len(reply) != reply_length:
                        problems.append(f"{len(reply)} of {reply_length} bytes")
                    else:
                        return reply
                    self._settle()
            except _LINK_ERRORS as exc:  # serial.SerialException is an OSError: the adapter went away
                raise self._drop(f"link lost during {what} ({exc})") from None
            tries = self.retries + 1
            if all(p == "no reply" for p in problems):
                raise DeviceTimeoutError(f"{self._where()}: no reply to {what} within {self.timeout} s "
                                         f"({tries} tries); check power, RS-485 wiring (A/B), baud rate and slave id")
            raise DeviceTimeoutError(f"{self._where()}: no valid reply to {what} in {tries} tries "
                                     f"({'; '.join(problems)}); check RS-485 wiring, termination and grounding")

    def _exchange(self, request: bytes, reply_length: int) -> bytes:
        port = self._serial
        # RTU: at least t3.5 of silence between frames, or the slave merges them.
        wait = self._last_activity + self.gap - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        port.reset_input_buffer()  # a late reply to an earlier try must not pass for this one
        port.write(request)
        try:
            return self._read_frame(port, reply_length)
        finally:
            self._last_activity = time.monotonic()

    def _read_frame(self, port: Any, reply_length: int) -> bytes:
        deadline = time.monotonic() + self.timeout
        reply = b""
        while not reply and time.monotonic() < deadline:
            reply = port.read(1)  # each read waits at most inter_byte_timeout
        if not reply:
            return b""
        # The rest arrives back to back; a silence longer than the inter-character timeout ends the frame.
        while len(reply) < reply_length:
            if len(reply) == 5 and reply[1] & 0x80:
                break  # an exception reply is 5 bytes
            chunk = port.read((5 if len(reply) < 5 else reply_length) - len(reply))
            if not chunk:
                break
            reply += chunk
        return reply

    def _settle(self) -> None:
        """After a bad frame, wait for the line to go quiet so leftovers are not read as the next reply."""
        while self._serial.read(64):
            pass
        self._last_activity = time.monotonic()

    # -- RobotiqTransport --------------------------------------------------
    def write(self, request: ActionRequest) -> None:
        frame = modbus.write_multiple_registers(self.slave, ACTION_REGISTER, request.to_bytes())
        reply = self._transact(frame, modbus.write_reply_length(), "the action request")
        modbus.parse_write_reply(reply, self.slave, ACTION_REGISTER, REGISTER_COUNT)

    def read(self) -> Status:
        frame = modbus.read_input_registers(self.slave, STATUS_REGISTER, REGISTER_COUNT)
        reply = self._transact(frame, modbus.read_reply_length(REGISTER_COUNT), "the status read")
        return Status.from_bytes(modbus.parse_read_reply(reply, self.slave, REGISTER_COUNT))

    def close(self) -> None:
        with self._lock:
            self._close_port()
