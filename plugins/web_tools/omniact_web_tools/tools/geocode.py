"""``geocode(query)``: a place name or address to coordinates, through
Nominatim (``/search?format=jsonv2``; OpenStreetMap's or your own), or offline
data."""

from __future__ import annotations

from typing import Any, Callable, Optional, Union

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, not_found
from ..settings import ToolSettings, UrlStr


class Params(SkillParams):
    query: str = Field(min_length=1, max_length=300, description="Place name or address to locate.")


class Place(ResultModel):
    name: str
    display_name: str
    latitude: float
    longitude: float
    kind: Optional[str]


class Result(ResultModel):
    query: str
    places: list[Place]


class Settings(ToolSettings):
    base_url: Optional[UrlStr] = "https://nominatim.openstreetmap.org"
    max_results: int = Field(default=3, ge=1, le=20)
    language: Optional[str] = Field(default="en", max_length=35, description="accept-language for names")


class _Hit(WireModel):
    lat: Union[str, float]
    lon: Union[str, float]
    display_name: str
    name: Optional[str] = None
    addresstype: Optional[str] = None
    type: Optional[str] = None


class Geocode(WebTool):
    """Find the coordinates of a place or address (latitude, longitude, full name)."""

    name = "geocode"
    informational = True
    Params = Params
    Result = Result
    Settings = Settings
    service = "nominatim"
    examples = (
        'where is <the Colosseum> on the map',
        'find the coordinates of <Paris>',
        'locate <Central Park>',
        'what are the coordinates of <Mount Fuji>',
        'show me where <the town hall> is on a map',
        'latitude and longitude of <the station>',
    )
    sentences = (
        "(where is|find|locate|show me) {query} on the map",
        "geocode {query}",
        "(what are|get|find) the coordinates (of|for) {query}",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        resp = env.http().get(f"{env.url()}/search", params={
            "q": params.query, "format": "jsonv2", "limit": s.max_results, "accept-language": s.language})
        hits = parse_wire(list[_Hit], resp.json(), "Nominatim")
        if not hits:
            raise SkillFailure(ResultCode.NOT_FOUND, f"Nominatim found no place for {params.query!r}", reason="not_found")
        try:
            places = [Place(name=h.name or h.display_name.split(",")[0], display_name=h.display_name,
                            latitude=float(h.lat), longitude=float(h.lon), kind=h.addresstype or h.type) for h in hits]
        except ValueError:
            raise SkillFailure(ResultCode.FAILED, "Nominatim sent coordinates that are not numbers",
                            reason="schema_mismatch") from None
        return Result(query=params.query, places=places)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        places = {p["name"]: p for p in env.data("places")["places"]}
        key = best_match(params.query, {n: p.get("aliases", []) for n, p in places.items()})
        if key is None:
            raise not_found("place", params.query, places)
        p = places[key]
        display = ", ".join(dict.fromkeys(x for x in (p["name"], p.get("admin"), p.get("country")) if x))
        return Result(query=params.query, places=[Place(name=p["name"], display_name=display, latitude=p["latitude"],
                                                        longitude=p["longitude"], kind=p.get("kind"))])

    def result_message(self, result: Result) -> str:
        top = result.places[0]
        return f"{top.display_name}: {top.latitude:.5f}, {top.longitude:.5f}"


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(Geocode())
