"""Connection guards: ur_rtde's constructors block forever (holding the GIL,
so a watchdog thread cannot help) on a peer that accepts but never answers.
Before handing the host to ur_rtde we speak the first RTDE exchange ourselves,
with a timeout: request protocol version 2 and expect an accepted reply."""

from __future__ import annotations

import socket
import struct

from omniact_sdk.hal import DeviceNotConnectedError

RTDE_REQUEST_PROTOCOL_VERSION = ord("V")
RTDE_PROTOCOL_VERSION = 2


def rtde_handshake(host: str, port: int, timeout: float, what: str) -> None:
    """Check that ``host:port`` is a live RTDE server (UR RTDE guide: packages are
    big-endian ``uint16 size, uint8 type, payload``; 'V' negotiates the version)."""
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.settimeout(timeout)
            sock.sendall(struct.pack(">HBH", 5, RTDE_REQUEST_PROTOCOL_VERSION, RTDE_PROTOCOL_VERSION))
            header = _recv_exact(sock, 3)
            size, kind = struct.unpack(">HB", header)
            payload = _recv_exact(sock, max(0, size - 3))
    except socket.timeout:
        raise DeviceNotConnectedError(
            f"{what}: {host}:{port} accepted the connection but sent no RTDE answer within {timeout:.1f} s"
        ) from None
    except OSError as exc:
        raise DeviceNotConnectedError(
            f"{what}: cannot reach {host}:{port} ({exc}); check the robot is on, networked and in remote control"
        ) from None
    if kind != RTDE_REQUEST_PROTOCOL_VERSION or not payload or payload[0] != 1:
        raise DeviceNotConnectedError(f"{what}: {host}:{port} refused RTDE protocol version {RTDE_PROTOCOL_VERSION}")


def _recv_exact(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise OSError("connection closed during the RTDE handshake")
        data += chunk
    return data


def connect(factory, what: str):  # type: ignore[no-untyped-def]
    """Build a ur_rtde interface; its RuntimeError becomes DeviceNotConnectedError."""
    try:
        return factory()
    except RuntimeError as exc:
        raise DeviceNotConnectedError(f"{what}: {exc}") from None


def _deadline_socket(host: str, port: int, timeout: float, what: str) -> socket.socket:
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as exc:
        raise DeviceNotConnectedError(
            f"{what}: cannot reach {host}:{port} ({exc}); check the robot is on, networked and in remote control"
        ) from None
    sock.settimeout(timeout)
    return sock


def _packet(sock: socket.socket) -> tuple[int, bytes]:
    size, kind = struct.unpack(">HB", _recv_exact(sock, 3))
    return kind, _recv_exact(sock, max(0, size - 3))


def rtde_stream_check(host: str, port: int, timeout: float, what: str) -> None:
    """Everything ur_rtde's RTDE constructors wait for, each step under ``timeout``:
    version accepted, controller version, an output recipe, start, one data package."""
    step = "connect"
    try:
        with _deadline_socket(host, port, timeout, what) as sock:
            step = "the protocol version"
            sock.sendall(struct.pack(">HBH", 5, RTDE_REQUEST_PROTOCOL_VERSION, RTDE_PROTOCOL_VERSION))
            kind, payload = _packet(sock)
            if kind != RTDE_REQUEST_PROTOCOL_VERSION or not payload or payload[0] != 1:
                raise DeviceNotConnectedError(f"{what}: {host}:{port} refused RTDE protocol version 2")
            step = "the controller version"
            sock.sendall(struct.pack(">HB", 3, ord("v")))
            kind, _ = _packet(sock)
            step = "the output setup"
            names = b"timestamp"
            sock.sendall(struct.pack(">HBd", 11 + len(names), ord("O"), 125.0) + names)
            while _packet(sock)[0] != ord("O"):
                pass
            step = "the start of the data stream"
            sock.sendall(struct.pack(">HB", 3, ord("S")))
            while _packet(sock)[0] != ord("U"):
                pass
            sock.sendall(struct.pack(">HB", 3, ord("P")))
    except socket.timeout:
        raise DeviceNotConnectedError(
            f"{what}: {host}:{port} accepted the connection but sent no RTDE answer to {step} within {timeout:.1f} s"
        ) from None
    except OSError as exc:
        raise DeviceNotConnectedError(f"{what}: {host}:{port} failed during {step}: {exc}") from None


def dashboard_check(host: str, port: int, timeout: float, what: str) -> str:
    """The dashboard server greets and answers ``PolyscopeVersion`` within ``timeout``
    (ur_rtde's RTDEControlInterface opens it first, and would wait forever)."""
    try:
        with _deadline_socket(host, port, timeout, what) as sock:
            f = sock.makefile("rb")
            if not f.readline():
                raise OSError("closed before the greeting")
            sock.sendall(b"PolyscopeVersion\n")
            version = f.readline().decode("utf-8", "replace").strip()
            sock.sendall(b"quit\n")
            return version
    except socket.timeout:
        raise DeviceNotConnectedError(
            f"{what}: the dashboard server {host}:{port} accepted the connection but did not answer "
            f"within {timeout:.1f} s"
        ) from None
    except OSError as exc:
        raise DeviceNotConnectedError(f"{what}: dashboard server {host}:{port}: {exc}") from None


def port_check(host: str, port: int, timeout: float, what: str) -> None:
    _deadline_socket(host, port, timeout, what).close()
