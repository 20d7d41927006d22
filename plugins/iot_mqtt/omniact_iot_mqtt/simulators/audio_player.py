"""A simulated audio player (Home Assistant ``media_player``)."""

from __future__ import annotations

import json
from typing import Any, Optional

from .device import SimulatedDevice

__all__ = ["SimAudioPlayer"]


class SimAudioPlayer(SimulatedDevice):
    """An ambient audio player speaking this plugin's ``omniact_json`` media
    player convention (docs/iot_mqtt.md)."""

    component = "media_player"

    def __init__(self, name: str, *, object_id: Optional[str] = None,
                 tracks: Optional[dict[str, list[str]]] = None, volume: int = 30) -> None:
        super().__init__(name, object_id=object_id)
        self.tracks = tracks or {
            "music": ["Morning Jazz", "Piano Classics", "Lo-fi Beats"],
            "white noise": ["Pink Noise", "Fan Hum"],
            "rain": ["Gentle Rain", "Thunderstorm"],
            "nature": ["Forest Birds", "Ocean Waves"],
            "podcast": ["Daily News"],
        }
        self.state = {"state": "stopped", "audio_type": None, "track": None, "volume": volume}

    def discovery(self) -> list[tuple[str, dict[str, Any]]]:
        return [(f"{self.prefix}/media_player/{self.object_id}/config", {
            "~": self.base, "name": None, "uniq_id": f"sim_{self.object_id}", "schema": "omniact_json",
            "cmd_t": "~/set", "stat_t": "~/state", "avty_t": "~/availability",
            "source_list": list(self.tracks), "tracks": self.tracks, "dev": self._device_block()})]

    def apply(self, topic: str, payload: bytes) -> bool:
        try:
            cmd = json.loads(payload)
        except ValueError:
            return False
        if not isinstance(cmd, dict):
            return False
        action = cmd.get("action", "play")
        if "volume" in cmd:
            self.state["volume"] = max(0, min(100, int(cmd["volume"])))
        if action == "play":
            kind = cmd.get("audio_type") or self.state["audio_type"] or next(iter(self.tracks))
            if kind not in self.tracks:
                return False
            track = cmd.get("track")
            if track is None or track not in self.tracks[kind]:
                track = self.state["track"] if self.state["audio_type"] == kind and self.state["track"] else self.tracks[kind][0]
            self.state.update(state="playing", audio_type=kind, track=track)
        elif action == "resume" and self.state["track"]:
            self.state["state"] = "playing"
        elif action == "pause" and self.state["state"] == "playing":
            self.state["state"] = "paused"
        elif action == "stop":
            self.state["state"] = "stopped"
        elif action != "set_volume":
            return False
        return True

    def corrupt(self) -> None:
        self.state["volume"] = (self.state["volume"] + 37) % 100
        if self.state["state"] == "playing":
            self.state["state"] = "paused"
