"""A simulated light, on Home Assistant discovery or Zigbee2MQTT."""

from __future__ import annotations

import json
import uuid
from typing import Any, Literal, Optional

from .device import SimulatedDevice

__all__ = ["SimLight"]


class SimLight(SimulatedDevice):
    """A dimmable light: Home Assistant JSON schema (abbreviated discovery keys,
    as Tasmota and ESPHome send them) or a Zigbee2MQTT light."""

    component = "light"

    def __init__(self, name: str, *, object_id: Optional[str] = None,
                 protocol: Literal["homeassistant", "zigbee2mqtt"] = "homeassistant",
                 brightness_scale: Optional[int] = None, on: bool = False, brightness_pct: int = 100) -> None:
        super().__init__(name, object_id=object_id)
        self.protocol = protocol
        self.scale = brightness_scale or (254 if protocol == "zigbee2mqtt" else 255)
        self.state = {"state": "ON" if on else "OFF", "brightness": round(brightness_pct * self.scale / 100)}
        if protocol == "homeassistant":
            self.state["color_mode"] = "brightness"

    @property
    def base(self) -> str:
        if self.protocol == "zigbee2mqtt":
            return f"{self.z2m_base}/{self.name}"
        return super().base

    @property
    def state_topic(self) -> str:
        return self.base if self.protocol == "zigbee2mqtt" else super().state_topic

    def availability_payload(self, online: bool) -> str:
        word = "online" if online else "offline"
        return json.dumps({"state": word}) if self.protocol == "zigbee2mqtt" else word

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        if self.protocol == "zigbee2mqtt":
            return []  # announced in the bridge's device list (SimulatedHome)
        return [(f"{self.prefix}/light/{self.object_id}/config", {
            "~": self.base, "name": None, "uniq_id": f"sim_{self.object_id}", "schema": "json",
            "cmd_t": "~/set", "stat_t": "~/state", "avty_t": "~/availability",
            "brightness": True, "bri_scl": self.scale, "sup_clrm": ["brightness"], "dev": self._device_block(),
        })]

    def z2m_entry(self) -> dict[str, Any]:
        return {"friendly_name": self.name, "ieee_address": f"0x{uuid.uuid5(uuid.NAMESPACE_DNS, self.name).hex[:16]}",
                "type": "Router", "supported": True,
                "definition": {"model": "SIM-LIGHT", "vendor": "OmniAct", "exposes": [{
                    "type": "light", "features": [
                        {"type": "binary", "name": "state", "property": "state", "value_on": "ON", "value_off": "OFF"},
                        {"type": "numeric", "name": "brightness", "property": "brightness",
                         "value_min": 0, "value_max": self.scale}]}]}}

    def apply(self, topic: str, payload: bytes) -> bool:
        try:
            cmd = json.loads(payload)
        except ValueError:
            return False
        if not isinstance(cmd, dict):
            return False
        if "brightness" in cmd:
            self.state["brightness"] = max(0, min(self.scale, int(cmd["brightness"])))
        state = str(cmd.get("state", "ON" if "brightness" in cmd else "")).upper()
        if state == "TOGGLE":
            state = "OFF" if self.state["state"] == "ON" else "ON"
        if state in ("ON", "OFF"):
            self.state["state"] = state
            if state == "ON" and not self.state["brightness"]:
                self.state["brightness"] = self.scale
        return True

    def corrupt(self) -> None:
        if self.state["state"] == "OFF":
            self.state["state"] = "ON"
            return
        b = self.state["brightness"]
        self.state["brightness"] = b - self.scale // 3 if b > self.scale // 2 else b + self.scale // 3
