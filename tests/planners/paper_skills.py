"""A fixture plugin for the planner tests: skills with the paper's names,
parameters and sentence templates (Tables ur5e-actions / keenon-actions).
They execute nothing: each returns OK with its parameters echoed. The tests
pin the intent planner's behaviour on this fixed action table; what the real
plugins' skills give is tested in test_real_plugins.py, and production
(the speech grammar included) only ever uses the installed skills."""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field

from omniact_sdk import hookimpl
from omniact_sdk.actions import ActionType, Domain, SkillResult
from omniact_sdk.skills import Skill, SkillContext, SkillParams


class _Echo(Skill):
    def execute(self, params: SkillParams, ctx: SkillContext) -> SkillResult:
        return SkillResult.success("stand-in: not executed", **params.model_dump())

    def describe(self, params):  # type: ignore[no-untyped-def]
        """The phrases the planner tests pin (the skills phrase themselves; see each override)."""
        args = ", ".join(f"{v}" for v in params.values() if v not in (None, "", "none"))
        return self.name.replace("_", " ") + (f" ({args})" if args else "")


class LightParams(SkillParams):
    device: str = Field(default="", description="light name")
    action: Literal["on", "off", "toggle", "brighten", "dim"] = Field(description="what to do")
    brightness: Optional[int] = Field(default=None, ge=0, le=100, description="percent")


class ControlLight(_Echo):
    """Turn a light on or off or set its brightness."""

    name = "control_light"

    def describe(self, p):  # type: ignore[no-untyped-def]
        if not p.get("device"):
            return super().describe(p)
        level = f" to {p['brightness']}%" if p.get("brightness") not in (None, "") else ""
        action = p.get("action", "on")
        if action in ("brighten", "dim", "toggle"):
            return f"{action} the {p['device']}"
        return f"turn {action} the {p['device']}{level}"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = LightParams
    sentences = (
        "(turn|switch) on [the] {device}|action=on",
        "(turn|switch) [the] {device} on|action=on",
        "(turn|switch) off [the] {device}|action=off",
        "(turn|switch) [the] {device} off|action=off",
        "(turn|switch) on [the] {device} (to|at) {brightness}[ ]%[ brightness]|action=on",
        "(turn|switch) [the] {device} on (to|at) {brightness}[ ]%[ brightness]|action=on",
        "set [the] {device} [brightness] to {brightness}[ ]%|action=on",
        "set [the] brightness of [the] {device} to {brightness}[ ]%|action=on",
        "(turn up|increase|raise) [the] brightness of [the] {device}|action=brighten",
        "(turn up|raise|increase|brighten) [the] {device}['s] brightness|action=brighten",
        "(brighten|turn up) [the] {device}|action=brighten",
        "(make|get) [the] {device} brighter|action=brighten",
        "(turn down|lower|decrease|dim) [the] {device}|action=dim",
    )


class ACParams(SkillParams):
    action: Literal["on", "off", "set", "cool", "heat"] = Field(description="what to do")
    temperature: Optional[int] = Field(default=None, ge=16, le=30, description="target in °C")
    fan_speed: Optional[Literal["low", "medium", "high", "auto"]] = None


class ControlAirConditioner(_Echo):
    """Control the air conditioner."""

    name = "control_air_conditioner"
    aliases = ("control_AC",)
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = ACParams
    sentences = (
        "(turn|switch) on the (air conditioner|ac|air con)|action=on",
        "(turn|switch) off the (air conditioner|ac|air con)|action=off",
        "set the (air conditioner|ac|temperature) to {temperature}[ ](degrees|°C)|action=set",
    )


class AudioParams(SkillParams):
    action: Literal["play", "pause", "resume", "stop", "set_volume"] = Field(description="what to do")
    audio_type: str = Field(default="", description="kind of audio, e.g. rain sounds, jazz")
    track: str = ""
    volume: Optional[int] = Field(default=None, ge=0, le=100)


class PlayAudio(_Echo):
    """Play or stop ambient audio."""

    name = "play_audio"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = AudioParams
    sentences = ("play [some] {audio_type}|action=play", "stop the (music|audio|sound)|action=stop")


class HomeModeParams(SkillParams):
    device: str = Field(default="", description="the smart-home device")
    option_id: str = Field(default="", description="option id")
    option_text: str = Field(default="", description="option text, e.g. 55°C or eco")


class SetHomeMode(_Echo):
    """Select a predefined smart-device mode."""

    name = "set_home_mode"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = HomeModeParams
    sentences = (
        "(set|switch|change|put) [the] {device} [mode] to {option_text}",
        "set [the] {device}['s] [target] temperature to {option_text}",
        "set [the] [target] temperature of [the] {device} to {option_text}",
        "(heat|warm) [the] water in [the] {device} to {option_text}",
        "(heat|warm) [the] water to {option_text}|device=water heater",
    )


class WeatherParams(SkillParams):
    location: str = Field(default="", description="city; empty: the deployment's home location")
    query: str = Field(min_length=1, description="what to ask, e.g. rain today")


class QueryWeatherApi(_Echo):
    """Weather or temperature query."""

    name = "query_weather_api"
    informational = True
    source_label = "the weather service"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = WeatherParams
    sentences = (
        "(check|tell me|find out|see) (whether|if) it (is|will be) going to rain [today]|query=rain today",
        "(check|tell me|find out|see) (whether|if) it (will|is going to) rain [today]|query=rain today",
        "(check|tell me|find out|see) (whether|if) (it is|it's) (raining|going to rain) [today]|query=rain today",
        "(is|will) it [going to] rain [today]|query=rain today",
        "(check|get) the weather [forecast] [for today]|query=weather today",
        "(what is|what's|how is) the weather [like] [today]|query=weather today",
        "check [the] (rain|weather) forecast [for today]|query=rain today",
        "do i need an umbrella [today]|query=rain today",
    )


class SearchParams(SkillParams):
    url: str = Field(default="", description="site to search; empty: the whole web")
    query: str = Field(min_length=1, description="search terms")


class WebSearch(_Echo):
    """Retrieve external information."""

    name = "web_search"
    informational = True
    source_label = "the web search"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = SearchParams
    sentences = ("(search|look up) [the web|online] for {query}", "look up {query} (online|on the web)")


class ChecklistParams(SkillParams):
    name: str = Field(min_length=1, description="which checklist")


class GetChecklist(_Echo):
    """Fetch the steps of a household checklist."""

    name = "get_checklist"
    informational = True
    source_label = "the checklist"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = ChecklistParams
    sentences = (
        "(check|get|show|read|look up|find) [me] the [simple] steps (for|of|to) {name}",
        "(get|show|read|open) [me] [the] {name} checklist",
        "(get|show|read|open) [me] [the] checklist (for|of) {name}",
        "what are the [simple] steps (for|of|to) {name}",
        "(find out|check) how to {name}",
    )


class PickParams(SkillParams):
    item_name: str = Field(min_length=1, description="object to move")
    source: str = Field(min_length=1, description="where it is now")
    target: str = Field(min_length=1, description="where to put it")


class PickAndPlace(_Echo):
    """Move a visible object in the arm's workspace."""

    name = "pick_and_place"

    def describe(self, p):  # type: ignore[no-untyped-def]
        if not p.get("item_name"):
            return super().describe(p)
        src = f" from the {p['source']}" if p.get("source") else ""
        return f"move the {p['item_name']}{src} to the {p.get('target', 'target')}"
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    agent = "ur5e_arm"
    Params = PickParams
    sentences = (
        "(put|place|move) [the] {item_name} (from|off|out of) [the] {source} (in|into|onto|on|to) [the] {target}",
        "(pick up|take|grab|get) [the] {item_name} (from|off|out of) [the] {source} and (put|place|drop|move) "
        "(it|them) (in|into|onto|on|to) [the] {target}",
        "(pick|take) [the] {item_name} (from|off|out of) [the] {source} and (put|place|drop|move) "
        "(it|them) (in|into|onto|on|to) [the] {target}",
        "(put|place|move|drop) [the] {item_name} (in|into|onto|on|to) [the] {target}",
        "(pick up|take|grab) [the] {item_name} and (put|place|drop|move) (it|them) (in|into|onto|on|to) [the] {target}",
        "(put|place|move) [the] {item_name} (in|into|onto|on|to) [the] {target} (from|off) [the] {source}",
    )


class NavigateParams(SkillParams):
    target_location: str = Field(min_length=1, description="a named place")
    with_item: str = Field(default="none", description="item carried; none")


class NavigateTo(_Echo):
    """Navigate to a home location."""

    name = "navigate_to"

    def describe(self, p):  # type: ignore[no-untyped-def]
        return f"go to the {p['target_location']}" if p.get("target_location") else super().describe(p)
    action_type = ActionType.ACT
    domain = Domain.PHYSICAL
    agent = "keenon_robot"
    Params = NavigateParams
    sentences = (
        "(go|move|navigate|drive|head) [over] to [the] {target_location} [area]",
        "(go|come) (in|into) [the] {target_location}",
        "(visit|reach) [the] {target_location} [area]",
    )


class ObservationParams(SkillParams):
    target: str = Field(default="", description="what or where to look at")


class GetObservation(_Echo):
    """Take a fresh observation of a target or the current view."""

    name = "get_observation"
    source_label = "the observation"

    def describe(self, p):  # type: ignore[no-untyped-def]
        return f"check the {p['target']}" if p.get("target") else "take a look"
    action_type = ActionType.SENSE
    domain = Domain.PHYSICAL
    Params = ObservationParams
    sentences = (
        "check (whether|if) [the] {target} is [still] (there|here|present|in place)",
        "check (whether|if) [the] {target} is [still] (on|in|at) [the] {place}",
        "(see|look) (whether|if) [the] {target} is [still] (there|here)",
        "(check|see|look) (whether|if) (there is|there's) [a|an|the] {target} [there|here]",
        "(check|look at|inspect|look for) [the] {target}",
        "(check|see) (whether|if) [the] {target} (is|are) [still] (on|in|at) [the] {place}",
        "(take a look|look around)",
    )


PAPER_SKILLS: tuple[type[Skill], ...] = (
    ControlLight, ControlAirConditioner, PlayAudio, SetHomeMode, QueryWeatherApi, WebSearch, GetChecklist,
    PickAndPlace, NavigateTo, GetObservation,
)


class PaperSkills:
    """The plugin: the paper's action table plus the core's ``speak`` and ``send_agent_message``."""

    @hookimpl
    def omniact_register_skills(self, register):  # type: ignore[no-untyped-def]
        from omniact_sdk.builtin import SendAgentMessage, Speak

        register(Speak())
        register(SendAgentMessage())
        for cls in PAPER_SKILLS:
            register(cls())
