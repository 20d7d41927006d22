"""What the gripper logic needs from a link to the gripper: write the action
request, read the status. Transports raise ``DeviceNotConnectedError`` when
the link is gone and ``DeviceTimeoutError`` when the gripper does not answer."""

from __future__ import annotations

from typing import Protocol

from .registers import ActionRequest, Status

__all__ = ["RobotiqTransport"]


class RobotiqTransport(Protocol):
    def write(self, request: ActionRequest) -> None:
        """Send the whole action request (all of rACT..rFR)."""

    def read(self) -> Status:
        """Read the whole status (gACT..gCU)."""

    def close(self) -> None:
        """Release the link; safe to call twice."""
