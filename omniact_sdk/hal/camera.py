"""Camera interface: timestamped RGB frames."""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Optional

from pydantic import Field

from .device import Device, DeviceConfig, readable

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True)
class Frame:
    """One image. ``image`` is an HxWx3 uint8 RGB array (``encoding`` ``rgb8``;
    a depth image is HxW, e.g. ``32FC1`` metres); ``timestamp`` is
    ``time.monotonic()`` at capture, ``sim_time`` the simulator clock if any.
    Every driver makes this same type, so pumps and buffers need not know which."""

    image: "np.ndarray"
    timestamp: float
    camera: str
    seq: int = 0
    sim_time: Optional[float] = None
    encoding: str = "rgb8"

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.image.shape)


class CameraConfig(DeviceConfig):
    width: int = Field(default=320, ge=16, le=4096)
    height: int = Field(default=240, ge=16, le=4096)
    fps: float = Field(default=10.0, gt=0, le=240)


class Camera(Device):
    kind: ClassVar[str] = "camera"
    Config: ClassVar[type[DeviceConfig]] = CameraConfig
    config: CameraConfig

    @property
    def observation_features(self) -> dict[str, Any]:
        return {"image": (self.config.height, self.config.width, 3)}

    @readable
    def read(self) -> Frame:
        """Capture one frame now."""
        return self._do_read()

    @abstractmethod
    def _do_read(self) -> Frame: ...

    def read_depth(self) -> Optional[Frame]:
        """A depth frame aligned to the colour image (``32FC1``, metres), or None for a
        camera without depth. Depth cameras (RealSense, the simulator's) override it."""
        return None
