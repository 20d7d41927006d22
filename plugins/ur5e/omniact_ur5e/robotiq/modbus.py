"""Modbus RTU framing for the Robotiq registers (Modbus over Serial Line
V1.02): CRC-16/MODBUS, the two functions a 2F-85 needs (16 write multiple
registers, 4 read input registers), reply checks and the RTU timing rules.
Pure functions: no serial port here."""

from __future__ import annotations

from omniact_sdk.hal import DeviceError

__all__ = [
    "EXCEPTION_NAMES", "FrameError", "ModbusExceptionError", "READ_INPUT_REGISTERS", "WRITE_MULTIPLE_REGISTERS",
    "char_time", "crc16", "inter_frame_gap", "parse_read_reply", "parse_write_reply", "read_input_registers",
    "with_crc", "write_multiple_registers",
]

READ_INPUT_REGISTERS = 0x04
WRITE_MULTIPLE_REGISTERS = 0x10

EXCEPTION_NAMES = {
    1: "illegal function", 2: "illegal data address", 3: "illegal data value", 4: "slave device failure",
    5: "acknowledge", 6: "slave device busy",
}


class FrameError(DeviceError, ValueError):
    """A reply that is not a valid answer to the request (CRC, length, address, function)."""


class ModbusExceptionError(DeviceError, RuntimeError):
    """The slave answered with a Modbus exception."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


def crc16(data: bytes) -> int:
    """CRC-16/MODBUS: reflected polynomial 0xA001, initial value 0xFFFF."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def with_crc(frame: bytes) -> bytes:
    crc = crc16(frame)
    return frame + bytes((crc & 0xFF, crc >> 8))  # low byte first on the wire


def crc_ok(frame: bytes) -> bool:
    return len(frame) >= 4 and crc16(frame[:-2]) == frame[-2] | frame[-1] << 8


def char_time(baudrate: int, bits_per_char: int = 10) -> float:
    """Seconds per character: 8N1 is 10 bits (start, 8 data, stop)."""
    return bits_per_char / baudrate


def inter_frame_gap(baudrate: int) -> float:
    """t3.5, the silence that ends a frame; fixed at 1.75 ms above 19200 baud."""
    return 0.00175 if baudrate > 19200 else 3.5 * char_time(baudrate, 11)


def write_multiple_registers(slave: int, address: int, data: bytes) -> bytes:
    if len(data) % 2:
        raise ValueError("register data must be a whole number of 16-bit registers")
    count = len(data) // 2
    return with_crc(bytes((slave, WRITE_MULTIPLE_REGISTERS, address >> 8, address & 0xFF, count >> 8, count & 0xFF,
                           len(data))) + data)


def read_input_registers(slave: int, address: int, count: int) -> bytes:
    return with_crc(bytes((slave, READ_INPUT_REGISTERS, address >> 8, address & 0xFF, count >> 8, count & 0xFF)))


def _check(reply: bytes, slave: int, function: int, length: int) -> None:
    if len(reply) >= 5 and reply[1] == function | 0x80 and crc_ok(reply[:5]):
        code = reply[2]
        raise ModbusExceptionError(f"Modbus exception {code} ({EXCEPTION_NAMES.get(code, 'unknown')}) "
                                   f"from slave {slave} to function {function}", code)
    if len(reply) != length:
        raise FrameError(f"reply of {len(reply)} bytes, expected {length}: {reply.hex(' ')}")
    if not crc_ok(reply):
        raise FrameError(f"reply failed its CRC check: {reply.hex(' ')}")
    if reply[0] != slave or reply[1] != function:
        raise FrameError(f"reply from slave {reply[0]} function {reply[1]}, expected slave {slave} "
                         f"function {function}")


def write_reply_length() -> int:
    return 8  # slave, function, address (2), count (2), CRC (2)


def read_reply_length(count: int) -> int:
    return 5 + 2 * count  # slave, function, byte count, data, CRC (2)


def parse_write_reply(reply: bytes, slave: int, address: int, count: int) -> None:
    _check(reply, slave, WRITE_MULTIPLE_REGISTERS, write_reply_length())
    if (reply[2] << 8 | reply[3], reply[4] << 8 | reply[5]) != (address, count):
        raise FrameError(f"write acknowledged for other registers: {reply.hex(' ')}")


def parse_read_reply(reply: bytes, slave: int, count: int) -> bytes:
    _check(reply, slave, READ_INPUT_REGISTERS, read_reply_length(count))
    if reply[2] != 2 * count:
        raise FrameError(f"reply byte count {reply[2]}, expected {2 * count}: {reply.hex(' ')}")
    return reply[3:-2]
