"""Fixtures: the UR controller emulator (``omniact-ursim``, its own process;
ur_rtde's constructors hold the GIL), the MuJoCo desk as the controller sees
it, and stand-ins for the Robotiq 2F-85 (the URCap's ASCII socket on loopback
and a Modbus RTU peer on a pseudo-terminal, both over simulated fingers with a
real gripper's acknowledgement lag). Every process and peer is closed after its test."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, Callable, Iterator

import pytest

from omniact_ur5e.robotiq.fingers import FingerModel, SimulatedFingers
from omniact_ur5e.ursim.launch import URSim, start_ursim

ACK_LAG = 0.02  # s: a real 2F-85 takes a request a few tens of ms after it was written


@pytest.fixture
def make_fingers() -> Callable[..., SimulatedFingers]:
    def make(**kwargs: Any) -> SimulatedFingers:
        kwargs.setdefault("ack_lag", ACK_LAG)
        return SimulatedFingers(**kwargs)

    return make


@pytest.fixture
def make_urcap(make_fingers: Callable[..., SimulatedFingers]) -> Iterator[Callable[..., Any]]:
    from omniact_ur5e.robotiq.urcap_peer import URCapPeer

    made: list[URCapPeer] = []

    def make(model: FingerModel | None = None) -> URCapPeer:
        peer = URCapPeer(model or make_fingers())
        made.append(peer)
        return peer

    yield make
    for peer in made:
        peer.close()


@pytest.fixture
def make_rtu_peer(make_fingers: Callable[..., SimulatedFingers], tmp_path: Any) -> Iterator[Callable[..., Any]]:
    """``make(model=None, **peer_options)``: a started ModbusRtuPeer whose
    ``path`` is a stable link to its pty (like /dev/serial/by-id/...)."""
    pytest.importorskip("serial", reason="the RTU tests need pyserial (omniact-ur5e[rtu])")
    from omniact_ur5e.robotiq.peer import ModbusRtuPeer

    made: list[ModbusRtuPeer] = []

    def make(model: FingerModel | None = None, **kwargs: Any) -> ModbusRtuPeer:
        kwargs.setdefault("link", str(tmp_path / f"robotiq-2f85-{len(made)}"))
        peer = ModbusRtuPeer(model or make_fingers(), **kwargs).start()
        made.append(peer)
        return peer

    yield make
    for peer in made:
        peer.close()


# Fast, still realistic: the unlock delay and gripper activation are shortened, nothing else.
FAST = ("--unlock-delay", "0.3", "--activation-time", "0.1")


@pytest.fixture
def make_ursim() -> Iterator[Callable[..., URSim]]:
    made: list[URSim] = []

    def factory(*args: str) -> URSim:
        sim = start_ursim(args=(*FAST, *args))
        made.append(sim)
        return sim

    yield factory
    for sim in made:
        sim.close()


@pytest.fixture
def ursim(make_ursim: Callable[..., URSim]) -> URSim:
    return make_ursim()


@pytest.fixture(scope="module")
def shared_ursim() -> Iterator[URSim]:
    sim = start_ursim(args=FAST)
    yield sim
    sim.close()


# -- the MuJoCo desk as the UR controller sees it (for --world tabletop) -------------------


@pytest.fixture
def desk() -> SimpleNamespace:
    """Seed, camera size, detector colours and the calibrated_grasp settings of the
    emulator's MuJoCo desk, in the UR controller's base frame."""
    from omniact_ur5e.ursim.mujoco_world import COLORS, HEIGHT, WIDTH, desk_calibration

    return SimpleNamespace(seed=0, width=WIDTH, height=HEIGHT, colors=COLORS, calibration=desk_calibration)
