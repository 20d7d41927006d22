"""``play_audio(action, audio_type, track, volume)``: an ambient audio player.

Home Assistant has no MQTT media player, so this plugin defines a small JSON
convention (docs/iot_mqtt.md): discovery on ``<prefix>/media_player/<id>/config``
with ``"schema": "omniact_json"``, JSON commands on ``command_topic`` and the
player's JSON state on ``state_topic``."""

from __future__ import annotations

from typing import Any, Callable, Literal, Optional

from pydantic import Field

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillContext, SkillParams

from ..devices import AUDIO, DeviceSpec, normalize_name
from ..hub import MqttHub
from ._common import MqttSkill, pick_device, verified

_STATE_AFTER = {"play": "playing", "resume": "playing", "pause": "paused", "stop": "stopped"}
_SOUND = "(music|audio|sound|sounds)"


class AudioParams(SkillParams):
    action: Literal["play", "pause", "resume", "stop", "set_volume"] = Field(
        default="play", description="play (an audio type and/or track), pause, resume, stop, or set_volume.")
    # Said with resume, pause or stop ("resume the podcast") they name what is playing, not a change:
    # planners leave them out of those calls.
    audio_type: Optional[str] = Field(default=None, max_length=64,
                                      description="Kind of audio, e.g. 'white noise', 'rain', 'music', 'nature', 'podcast'.",
                                      json_schema_extra={"only_with": {"action": ["play"]}})
    track: Optional[str] = Field(default=None, max_length=128, description="A specific track to play.",
                                 json_schema_extra={"only_with": {"action": ["play"]}})
    volume: Optional[int] = Field(default=None, ge=0, le=100, description="Volume in percent.")


class PlayAudio(MqttSkill):
    """Play, pause, resume or stop ambient audio on the home audio player, pick
    the audio type or track and set the volume. Verified by the player's state."""

    name = "play_audio"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = AudioParams
    kind = AUDIO
    controls = "audio_devices"  # the world key iot_mqtt publishes for this kind
    examples = (
        'put on some music|action=play',
        'play something relaxing|action=play',
        'I want to listen to music|action=play',
        'play white noise|action=play',
        'some rain sounds please|action=play',
        'put a podcast on|action=play',
        'play nature sounds|action=play',
        "it's too quiet in here, some music maybe|action=play",
        'pause the music|action=pause',
        'hold the audio for a second|action=pause',
        'resume the music|action=resume',
        'keep playing the podcast|action=resume',
        'stop the music|action=stop',
        'silence the speaker|action=stop',
        'enough music for now|action=stop',
        'turn the speaker off|action=stop',
        'volume to 30 percent|action=set_volume',
        'turn the music down to 20|action=set_volume',
        'make the speaker louder, 60 percent|action=set_volume',
        'set the audio player volume to 40|action=set_volume',
        'play the track <Ocean Waves>|action=play',
        'play music at 25 percent volume|action=play',
    )
    sentences = (
        "play [some] {audio_type}|action=play",
        "play [some] {audio_type} (at|with) [volume] {volume}[ ]%|action=play",
        "play [the] track {track}|action=play",
        f"pause [the] {_SOUND}|action=pause",
        f"(resume|continue) [the] {_SOUND}|action=resume",
        f"stop [the] {_SOUND}|action=stop",
        f"(stop|turn off) [the] {{audio_type}} {_SOUND}|action=stop",
        "(set|turn) the volume to {volume}[ ]%|action=set_volume",
    )

    def run(self, params: AudioParams, ctx: SkillContext, hub: MqttHub, timeout: float) -> SkillResult:
        spec = pick_device(hub, AUDIO, "", hub.settings.audio_player, ())
        command, expect = plan_audio(spec, params)
        return verified(hub, spec, [(spec.command_topic, command)], audio_matcher(expect), expect, _view,
                        ctx, timeout)


def _choose(value: str, choices: list[str], what: str, spec: DeviceSpec) -> str:
    for choice in choices:
        if normalize_name(choice) == normalize_name(value):
            return choice
    raise SkillFailure(ResultCode.REJECTED, f"{spec.name} has no {what} {value!r}; it offers: {', '.join(choices)}",
                  device=spec.name, choices=choices)


def plan_audio(spec: DeviceSpec, params: AudioParams) -> tuple[dict[str, Any], dict[str, Any]]:
    types: list[str] = spec.capabilities.get("audio_types", [])
    tracks: dict[str, list[str]] = spec.capabilities.get("tracks", {})
    command: dict[str, Any] = {"action": params.action}
    expect: dict[str, Any] = {}
    if params.action == "set_volume" and params.volume is None:
        raise SkillFailure(ResultCode.INVALID, "action 'set_volume' needs a volume (0-100)")
    if params.audio_type is not None:
        audio_type = _choose(params.audio_type, types, "audio type", spec) if types else params.audio_type
        command["audio_type"] = expect["audio_type"] = audio_type
    if params.track is not None:
        pool = tracks.get(expect.get("audio_type", ""), []) or [t for ts in tracks.values() for t in ts]
        track = _choose(params.track, pool, "track", spec) if pool else params.track
        command["track"] = expect["track"] = track
    if params.volume is not None:
        command["volume"] = expect["volume"] = params.volume
    if params.action in _STATE_AFTER:
        expect["state"] = _STATE_AFTER[params.action]
    return command, expect


def audio_matcher(expect: dict[str, Any]) -> Callable[[dict[str, Any]], bool]:
    def matches(values: dict[str, Any]) -> bool:
        for key, want in expect.items():
            got = values.get(key)
            if key == "volume":
                try:
                    if round(float(got)) != want:
                        return False
                except (TypeError, ValueError):
                    return False
            elif str(got) != str(want):
                return False
        return True

    return matches


def _view(values: dict[str, Any]) -> dict[str, Any]:
    return {k: values[k] for k in ("state", "audio_type", "track", "volume") if k in values}


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(PlayAudio())
