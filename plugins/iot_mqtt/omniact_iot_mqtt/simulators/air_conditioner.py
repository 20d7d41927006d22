"""A simulated air conditioner (Home Assistant ``climate``)."""

from __future__ import annotations

from typing import Any, Iterable, Optional

from .device import SimulatedDevice

__all__ = ["SimClimate"]


class SimClimate(SimulatedDevice):
    """An air conditioner as a Home Assistant ``climate``: one command topic per
    attribute, one JSON state topic read through ``{{ value_json.X }}``."""

    component = "climate"

    def __init__(self, name: str, *, object_id: Optional[str] = None,
                 modes: Iterable[str] = ("off", "cool", "heat", "auto", "dry", "fan_only"),
                 fan_modes: Iterable[str] = ("auto", "low", "medium", "high"),
                 min_temp: float = 16, max_temp: float = 30, temp_step: float = 0.5) -> None:
        super().__init__(name, object_id=object_id)
        self.modes, self.fan_modes = list(modes), list(fan_modes)
        self.min_temp, self.max_temp, self.temp_step = min_temp, max_temp, temp_step
        self.state = {"mode": "off", "temperature": 24.0, "fan_mode": "auto", "current_temperature": 27.0}

    def command_topics(self) -> list[str]:
        return [f"{self.base}/{a}/set" for a in ("mode", "temperature", "fan_mode")]

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        cfg: dict[str, Any] = {"~": self.base, "name": None, "uniq_id": f"sim_{self.object_id}",
                               "avty_t": "~/availability", "dev": self._device_block(),
                               "modes": self.modes, "fan_modes": self.fan_modes, "min_temp": self.min_temp,
                               "max_temp": self.max_temp, "temp_step": self.temp_step, "temperature_unit": "C",
                               "curr_temp_t": "~/state", "curr_temp_tpl": "{{ value_json.current_temperature }}"}
        for attr in ("mode", "temperature", "fan_mode"):
            cfg[f"{attr}_command_topic"] = f"~/{attr}/set"
            cfg[f"{attr}_state_topic"] = "~/state"
            cfg[f"{attr}_state_template"] = "{{ value_json.%s }}" % attr
        return [(f"{self.prefix}/climate/{self.object_id}/config", cfg)]

    def apply(self, topic: str, payload: bytes) -> bool:
        attr = topic[len(self.base) + 1:].split("/")[0]
        text = payload.decode("utf-8", "replace").strip()
        if attr == "mode" and text in self.modes:
            self.state["mode"] = text
        elif attr == "fan_mode" and text in self.fan_modes:
            self.state["fan_mode"] = text
        elif attr == "temperature":
            try:
                value = float(text)
            except ValueError:
                return False
            self.state["temperature"] = max(self.min_temp, min(self.max_temp, value))
        else:
            return False
        return True

    def corrupt(self) -> None:
        t = self.state["temperature"]
        self.state["temperature"] = t - 2 if t + 2 > self.max_temp else t + 2
        others = [m for m in self.modes if m not in (self.state["mode"], "off")]
        if self.state["mode"] != "off" and others:
            self.state["mode"] = others[0]
