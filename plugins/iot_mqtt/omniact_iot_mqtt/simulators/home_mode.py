"""A simulated ``select`` (the home-mode controller, the water heater's target temperature)."""

from __future__ import annotations

from typing import Any, Iterable, Optional

from .device import SimulatedDevice

__all__ = ["SimSelect"]


class SimSelect(SimulatedDevice):
    """A Home Assistant ``select``: raw option strings in and out."""

    component = "select"

    def __init__(self, name: str, options: Iterable[str], *, initial: Optional[str] = None,
                 object_id: Optional[str] = None, entity_name: Optional[str] = None) -> None:
        super().__init__(name, object_id=object_id)
        self.options = list(options)
        self.entity_name = entity_name
        self.state = {"option": initial or self.options[0]}

    def state_payload(self) -> str:
        return str(self.state["option"])

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        return [(f"{self.prefix}/select/{self.object_id}/config", {
            "~": self.base, "name": self.entity_name, "uniq_id": f"sim_{self.object_id}",
            "cmd_t": "~/set", "stat_t": "~/state", "avty_t": "~/availability", "ops": self.options,
            "dev": self._device_block()})]

    def apply(self, topic: str, payload: bytes) -> bool:
        text = payload.decode("utf-8", "replace")
        if text not in self.options:
            return False  # a real select ignores options it does not have
        self.state["option"] = text
        return True

    def corrupt(self) -> None:
        others = [o for o in self.options if o != self.state["option"]]
        self.state["option"] = others[0]
