"""``geocode(query)``: a place name or address to coordinates, through
Nominatim (``/search?format=jsonv2``; OpenStreetMap's or your own), or offline
data."""

from __future__ import annotations

import re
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
    searched: str  # the text the service matched (the query without a leading "the", ...)
    places: list[Place]


_DETERMINER = re.compile(r"^(?:the|a|an|this|that|my|our|your)\s+", re.IGNORECASE)


def search_forms(query: str) -> list[str]:
    """What to send, in order: the query without leading determiners and without
    trailing punctuation ("the Eiffel Tower?" -> "Eiffel Tower"), then the query as
    given, for names that start with one ("The Hague")."""
    given = " ".join(query.split()).strip(" ?!.,;:")
    bare = given
    while _DETERMINER.match(bare):
        bare = _DETERMINER.sub("", bare, count=1)
    return list(dict.fromkeys(f for f in (bare, given) if f))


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
        forms = search_forms(params.query)
        if not forms:
            raise SkillFailure(ResultCode.INVALID, "the place to look up is empty", reason="no_location")
        http = env.http()
        hits: list[_Hit] = []
        for searched in forms:  # Nominatim matches every word: "the eiffel tower" finds nothing
            resp = http.get(f"{env.url()}/search", params={
                "q": searched, "format": "jsonv2", "limit": s.max_results, "accept-language": s.language})
            hits = parse_wire(list[_Hit], resp.json(), "Nominatim")
            if hits:
                break
        if not hits:
            raise SkillFailure(ResultCode.NOT_FOUND, f"Nominatim found no place for {params.query!r} "
                               f"(searched: {' | '.join(forms)})", reason="not_found")
        try:
            places = [Place(name=h.name or h.display_name.split(",")[0], display_name=h.display_name,
                            latitude=float(h.lat), longitude=float(h.lon), kind=h.addresstype or h.type) for h in hits]
        except ValueError:
            raise SkillFailure(ResultCode.FAILED, "Nominatim sent coordinates that are not numbers",
                            reason="schema_mismatch") from None
        return Result(query=params.query, searched=searched, places=places)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        places = {p["name"]: p for p in env.data("places")["places"]}
        key = best_match(params.query, {n: p.get("aliases", []) for n, p in places.items()})
        if key is None:
            raise not_found("place", params.query, places)
        p = places[key]
        display = ", ".join(dict.fromkeys(x for x in (p["name"], p.get("admin"), p.get("country")) if x))
        return Result(query=params.query, searched=params.query, places=[Place(name=p["name"], display_name=display, latitude=p["latitude"],
                                                        longitude=p["longitude"], kind=p.get("kind"))])

    def result_message(self, result: Result) -> str:
        top = result.places[0]
        return (f"{top.display_name} is at latitude {top.latitude:.4f}, longitude {top.longitude:.4f}.")


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(Geocode())
