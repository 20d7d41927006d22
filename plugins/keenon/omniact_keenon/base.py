"""``keenon.base``: the Keenon robot as a HAL ``MobileBase``.

The deployment names the places the planner may use (``locations``, with
``allowed_locations`` as the safety list); at configure time the driver checks
that the robot's own map knows every one of them, so a typo is caught before the
first ``navigate_to``, not in the middle of a task."""

from __future__ import annotations

import time
from typing import Any, ClassVar

from pydantic import Field

from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import BaseState, DeviceConfig, DeviceStateError, MobileBase, MobileBaseConfig, NavStatus, Pose2D

from .bridge import BridgeClient, BridgeError


class KeenonConfig(MobileBaseConfig):
    bridge_url: str = Field(description="the bridge's base URL, e.g. http://192.168.1.20:8090")
    timeout: float = Field(default=2.0, gt=0, description="per request, seconds")


def _state(data: dict[str, Any]) -> BaseState:
    pose = data.get("pose") or {}
    try:
        status = NavStatus(str(data.get("state", "failed")))
    except ValueError:
        status = NavStatus.FAILED
    return BaseState(
        status=status,
        pose=Pose2D(x=float(pose.get("x", 0.0)), y=float(pose.get("y", 0.0)), theta=float(pose.get("theta", 0.0))),
        location=data.get("location"),
        target=data.get("target"),
        message=str(data.get("message", "")),
        timestamp=time.monotonic(),
    )


class KeenonBase(MobileBase):
    kind: ClassVar[str] = "mobile_base"
    Config: ClassVar[type[DeviceConfig]] = KeenonConfig
    config: KeenonConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._bridge = BridgeClient(self.config.bridge_url, self.config.timeout)
        self.robot_places: dict[str, Pose2D] = {}

    def _on_configure(self) -> None:
        places = self._bridge.get("/places").get("places", {})
        self.robot_places = {n: Pose2D(**p) for n, p in places.items()}
        missing = sorted(set(self.config.locations) - set(self.robot_places))
        if missing:
            raise ConfigError(
                f"{self.name}: places not on the robot's map: {', '.join(missing)}; "
                f"the robot knows: {', '.join(sorted(self.robot_places)) or 'none'}"
            )
        self._do_status()

    def _do_go_to(self, name: str, pose: Pose2D) -> None:
        status, body = self._bridge.post("/navigate", {"place": name})
        if status == 409:
            raise DeviceStateError(f"{self.name}: the robot is busy ({body})")
        if status != 202:
            raise BridgeError(status, body)

    def _do_cancel(self) -> None:
        self._bridge.post("/cancel")

    def _do_status(self) -> BaseState:
        return _state(self._bridge.get("/status"))
