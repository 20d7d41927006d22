"""``ur5e.robotiq_2f85_rtu_peer``: the Modbus RTU stand-in as a deployment
device, so a deployment file can put the driver's protocol in the loop. It
serves a 2F-85's registers on a pty (``link``) from simulated fingers or
from any Gripper driver built in the same process, such as
``sim_mujoco.gripper`` in the arm's world. List it before the
``ur5e.robotiq_2f85_rtu`` device that opens ``link``."""

from __future__ import annotations

from typing import Any, ClassVar, Optional

from pydantic import Field

from omniact_sdk.hal import Device, DeviceConfig, DeviceNotConnectedError, Gripper

__all__ = ["Robotiq2F85RtuPeer", "Robotiq2F85RtuPeerConfig"]


class Robotiq2F85RtuPeerConfig(DeviceConfig):
    link: str = Field(default="/tmp/omniact-robotiq-2f85", description="path of the symlink to the pty")
    slave: int = Field(default=9, ge=1, le=247)
    ack_lag: float = Field(default=0.02, ge=0, description="s before a request takes effect and is echoed")
    backend: str = Field(default="", description="a Gripper driver whose fingers answer ('' = simulated fingers)")
    backend_config: dict[str, Any] = Field(default_factory=dict, description="that driver's config")
    object_at: Optional[int] = Field(default=None, ge=0, le=255, description="simulated fingers: object count")


class Robotiq2F85RtuPeer(Device):
    """A stand-in gripper on a serial line; not a Gripper itself."""

    kind: ClassVar[str] = "stand_in"
    Config: ClassVar[type[DeviceConfig]] = Robotiq2F85RtuPeerConfig
    config: Robotiq2F85RtuPeerConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self.peer: Any = None
        self.backend: Optional[Gripper] = None

    def _on_configure(self) -> None:
        from .fingers import DeviceFingers, FingerModel, SimulatedFingers
        from .peer import ModbusRtuPeer

        cfg = self.config
        model: FingerModel
        if cfg.backend:
            self.backend = _build_gripper(cfg.backend, cfg.backend_config, f"{self.name}.fingers")
            model = DeviceFingers(self.backend, ack_lag=cfg.ack_lag)
        else:
            model = SimulatedFingers(ack_lag=cfg.ack_lag, object_at=cfg.object_at)
        try:
            self.peer = ModbusRtuPeer(model, slave=cfg.slave, link=cfg.link).start()
        except OSError as exc:
            self._release_backend()
            raise DeviceNotConnectedError(f"{self.name}: cannot open a pty at {cfg.link}: {exc}") from None

    def _on_cleanup(self) -> None:
        if self.peer is not None:
            self.peer.close()
            self.peer = None
        self._release_backend()

    def _release_backend(self) -> None:
        if self.backend is not None:
            self.backend.shutdown()
            self.backend = None


def _build_gripper(driver: str, config: dict[str, Any], name: str) -> Gripper:
    from omniact_sdk.plugins import PluginHost, resolve

    drivers = PluginHost().drivers()
    if driver not in drivers:
        raise DeviceNotConnectedError(f"backend {driver!r} is not a known driver; known: {', '.join(sorted(drivers))}")
    device = resolve(drivers[driver])(config, name=name)
    if not isinstance(device, Gripper):
        raise DeviceNotConnectedError(f"backend {driver!r} is a {type(device).__name__}, not a Gripper")
    try:
        device.configure()
        device.activate()
    except BaseException:
        device.shutdown()
        raise
    return device
