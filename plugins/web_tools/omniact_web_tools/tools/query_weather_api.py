"""``query_weather_api(location, query)``: Open-Meteo forecast (with its
geocoding API for place names), or a deterministic climate model offline.

The answer always carries ``precipitation_probability`` and ``will_rain`` so
"check whether it is going to rain today" has a yes/no.
"""

from __future__ import annotations

import hashlib
import re
from datetime import date, timedelta
from typing import Any, Callable, Optional

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import best_match, normalize, not_found
from ..settings import ToolSettings, UrlStr

FORECAST_DAYS = 16  # Open-Meteo's horizon

# WMO weather interpretation codes, as Open-Meteo documents them.
WMO = {
    0: "clear sky", 1: "mainly clear", 2: "partly cloudy", 3: "overcast", 45: "fog", 48: "rime fog",
    51: "light drizzle", 53: "drizzle", 55: "dense drizzle", 56: "freezing drizzle", 57: "dense freezing drizzle",
    61: "light rain", 63: "rain", 65: "heavy rain", 66: "freezing rain", 67: "heavy freezing rain",
    71: "light snow", 73: "snow", 75: "heavy snow", 77: "snow grains", 80: "light rain showers",
    81: "rain showers", 82: "violent rain showers", 85: "snow showers", 86: "heavy snow showers",
    95: "thunderstorm", 96: "thunderstorm with hail", 99: "thunderstorm with heavy hail",
}
_SNOW_CODES = {71, 73, 75, 77, 85, 86}
_WET_CODES = set(range(51, 68)) | {80, 81, 82, 95, 96, 99} | _SNOW_CODES
_HOME_WORDS = {"", "home", "here", "current location", "my location", "local", "house"}
_WEEKDAYS = ["monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday"]
_LATLON = re.compile(r"^\s*(-?\d{1,2}(?:\.\d+)?)\s*,\s*(-?\d{1,3}(?:\.\d+)?)\s*$")


class Params(SkillParams):
    location: Optional[str] = Field(default=None, max_length=200,
                                    description="Place name or 'lat,lon'; empty for the home location.")
    query: Optional[str] = Field(default=None, max_length=300,
                                 description="What to know, e.g. 'rain today', 'temperature tomorrow', '2026-05-01'.")


class Result(ResultModel):
    location: str
    country: Optional[str]
    latitude: float
    longitude: float
    timezone: str
    date: str
    summary: str
    weather_code: int
    temperature_max_c: Optional[float]
    temperature_min_c: Optional[float]
    current_temperature_c: Optional[float]
    precipitation_probability: Optional[int]
    precipitation_mm: Optional[float]
    will_rain: bool  # precipitation (rain or snow) expected
    answer: str


class Settings(ToolSettings):
    base_url: Optional[UrlStr] = "https://api.open-meteo.com"
    geocoding_url: Optional[UrlStr] = "https://geocoding-api.open-meteo.com"
    default_location: Optional[str] = Field(default=None, description="used when no location is given")
    rain_threshold: int = Field(default=50, ge=1, le=100, description="probability (%) from which will_rain is true")


class _Place(WireModel):
    name: str
    latitude: float
    longitude: float
    country: Optional[str] = None
    timezone: Optional[str] = None


class _Geocoding(WireModel):
    results: list[_Place] = []


class _Daily(WireModel):
    time: list[str]
    weather_code: list[Optional[int]]
    temperature_2m_max: list[Optional[float]]
    temperature_2m_min: list[Optional[float]]
    precipitation_sum: list[Optional[float]]
    precipitation_probability_max: list[Optional[int]]


class _Current(WireModel):
    temperature_2m: Optional[float] = None


class _Forecast(WireModel):
    timezone: str = "GMT"
    daily: _Daily
    current: Optional[_Current] = None


def target_day(query: Optional[str], today: date) -> date:
    """The day a weather question is about: ISO date, weekday, today/tomorrow."""
    text = normalize(query or "")
    iso = re.search(r"\b(\d{4})-(\d{2})-(\d{2})\b", query or "")
    if iso:
        try:
            day = date(int(iso[1]), int(iso[2]), int(iso[3]))
        except ValueError:
            raise SkillFailure(ResultCode.INVALID, f"{iso[0]} is not a valid date", reason="bad_date") from None
    elif "day after tomorrow" in text:
        day = today + timedelta(days=2)
    elif "tomorrow" in text:
        day = today + timedelta(days=1)
    else:
        day = today
        for i, name in enumerate(_WEEKDAYS):
            if name in text.split():
                day = today + timedelta(days=(i - today.weekday()) % 7)
                break
    if not today <= day < today + timedelta(days=FORECAST_DAYS):
        raise SkillFailure(ResultCode.INVALID, f"{day.isoformat()} is outside the forecast range "
                        f"({today.isoformat()} to {(today + timedelta(days=FORECAST_DAYS - 1)).isoformat()})",
                        reason="bad_date")
    return day


def rain_answer(place: str, day: date, today: date, prob: Optional[int], mm: Optional[float], code: int,
                threshold: int) -> tuple[bool, str]:
    """Whether it will rain, and a sentence saying so."""
    wet_code = code in _WET_CODES
    if prob is not None:
        will = prob >= threshold or (wet_code and prob >= threshold // 2)
    else:
        will = wet_code or (mm or 0.0) >= 1.0
    kind = "snow" if code in _SNOW_CODES else "rain"
    when = "today" if day == today else ("tomorrow" if day == today + timedelta(days=1) else f"on {day.isoformat()}")
    chance = f" ({prob}% chance of precipitation)" if prob is not None else ""
    if will:
        return True, f"Yes, {kind} is likely in {place} {when}{chance}: {WMO.get(code, kind)}."
    return False, f"No, rain is unlikely in {place} {when}{chance}: {WMO.get(code, 'dry')}."


class QueryWeather(WebTool):
    """Weather forecast for a place and day: conditions, temperatures, and whether
    it will rain (precipitation probability plus a yes/no answer)."""

    name = "query_weather_api"
    informational = True
    source_label = "the weather service"
    Params = Params
    Result = Result
    Settings = Settings
    service = "open_meteo"
    examples = (
        'how warm will it be tomorrow|query=temperature tomorrow',
        'is it sunny today|query=weather today',
        'will it rain today|query=rain today',
        'do I need an umbrella today|query=rain today',
        'is it going to be wet later|query=rain today',
        'any rain tomorrow|query=rain tomorrow',
        "what's the weather like|query=weather today",
        "how's the weather today|query=weather today",
        "what's the forecast for tomorrow|query=weather tomorrow",
        'how hot is it outside|query=temperature today',
        'how cold will it be tomorrow|query=temperature tomorrow',
        "what's the temperature outside|query=temperature today",
        'weather in <Paris>|query=weather today',
        'is it raining in <London>|query=rain today',
        'should I take a jacket tomorrow|query=weather tomorrow',
    )
    sentences = (
        "(check|see|tell me|find out) (whether|if) it (is|will be) going to rain [today] [in {location}]|query=rain today",
        "(check|see|tell me|find out) (whether|if) it (will|is going to) rain [today] [in {location}]|query=rain today",
        "(is|will) it [going to] rain [today] [in {location}]|query=rain today",
        "(is|will) it [going to] rain tomorrow [in {location}]|query=rain tomorrow",
        "(what is|what's|how is) the weather [like] [today] [in {location}]|query=weather today",
        "(what is|what's|how is) the weather [like] tomorrow [in {location}]|query=weather tomorrow",
        "(what is|what's) the temperature [outside] [in {location}]|query=temperature today",
        "(check|get) the weather [forecast] [for {location}]|query=weather today",
        "do i need an umbrella [today] [in {location}]|query=rain today",
    )

    # -- location ---------------------------------------------------------
    def _location_name(self, params: Params, env: ToolEnv, home: Optional[str]) -> str:
        s: Settings = env.settings  # type: ignore[assignment]
        raw = (params.location or "").strip()
        if normalize(raw) in _HOME_WORDS:
            raw = s.default_location or home or ""
            if not raw:
                raise SkillFailure(ResultCode.INVALID, "no location given and settings.web_tools.query_weather_api."
                                "default_location is not set", reason="no_location")
        return raw

    # -- providers --------------------------------------------------------
    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        http = env.http()
        key = env.api_key()
        name = self._location_name(params, env, None)
        latlon = _LATLON.match(name)
        if latlon:
            place = _Place(name=name, latitude=float(latlon[1]), longitude=float(latlon[2]))
        else:
            resp = http.get(f"{env.url('geocoding_url')}/v1/search",
                            params={"name": name, "count": 1, "language": "en", "format": "json", "apikey": key})
            found = parse_wire(_Geocoding, resp.json(), "Open-Meteo geocoding").results
            if not found:
                raise SkillFailure(ResultCode.NOT_FOUND, f"Open-Meteo geocoding knows no place called {name!r}",
                                reason="not_found")
            place = found[0]
        today = env.now().date()
        day = target_day(params.query, today)
        resp = http.get(f"{env.url()}/v1/forecast", params={
            "latitude": place.latitude, "longitude": place.longitude,
            "daily": "weather_code,temperature_2m_max,temperature_2m_min,precipitation_sum,precipitation_probability_max",
            "current": "temperature_2m,weather_code", "timezone": place.timezone or "auto",
            "start_date": day.isoformat(), "end_date": day.isoformat(), "apikey": key})
        fc = parse_wire(_Forecast, resp.json(), "Open-Meteo forecast")
        try:
            i = fc.daily.time.index(day.isoformat())
            code = fc.daily.weather_code[i]
            tmax, tmin = fc.daily.temperature_2m_max[i], fc.daily.temperature_2m_min[i]
            mm, prob = fc.daily.precipitation_sum[i], fc.daily.precipitation_probability_max[i]
        except (ValueError, IndexError):
            raise SkillFailure(ResultCode.FAILED, f"Open-Meteo forecast has no entry for {day.isoformat()}",
                            reason="schema_mismatch") from None
        code = int(code or 0)
        will, answer = rain_answer(place.name, day, today, prob, mm, code, s.rain_threshold)
        current = fc.current.temperature_2m if fc.current is not None and day == today else None
        return Result(location=place.name, country=place.country, latitude=place.latitude, longitude=place.longitude,
                      timezone=fc.timezone, date=day.isoformat(), summary=WMO.get(code, f"code {code}"),
                      weather_code=code, temperature_max_c=tmax, temperature_min_c=tmin,
                      current_temperature_c=current, precipitation_probability=prob, precipitation_mm=mm,
                      will_rain=will, answer=answer)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        data = env.data("places")
        places = {p["name"]: p for p in data["places"] if "climate" in p}
        name = self._location_name(params, env, data.get("home"))
        key = best_match(name, {n: p.get("aliases", []) for n, p in places.items()})
        if key is None:
            raise not_found("place with offline weather", name, places)
        place = places[key]
        today = env.now().date()
        day = target_day(params.query, today)
        w = offline_weather(place, day)
        will, answer = rain_answer(place["name"], day, today, w["prob"], w["mm"], w["code"], s.rain_threshold)
        current = None
        if day == today:
            hour = env.now().hour + env.now().minute / 60
            warmth = max(0.0, 1 - abs(hour - 15) / 12)  # coolest before dawn, warmest mid-afternoon
            current = round(w["tmin"] + (w["tmax"] - w["tmin"]) * warmth, 1)
        return Result(location=place["name"], country=place.get("country"), latitude=place["latitude"],
                      longitude=place["longitude"], timezone=place["timezone"], date=day.isoformat(),
                      summary=WMO[w["code"]], weather_code=w["code"], temperature_max_c=w["tmax"],
                      temperature_min_c=w["tmin"], current_temperature_c=current,
                      precipitation_probability=w["prob"], precipitation_mm=w["mm"], will_rain=will, answer=answer)

    def result_message(self, result: Result) -> str:
        temps = ""
        if result.temperature_max_c is not None and result.temperature_min_c is not None:
            temps = f" {result.temperature_min_c:.0f} to {result.temperature_max_c:.0f} °C."
        return result.answer + temps


def offline_weather(place: dict[str, Any], day: date) -> dict[str, Any]:
    """Deterministic weather for a place and day from its monthly climate."""
    digest = hashlib.sha256(f"{place['name']}|{day.isoformat()}".encode()).digest()
    u1, u2, u3 = (int.from_bytes(digest[i:i + 4], "big") / 2**32 for i in (0, 4, 8))
    clim = place["climate"]
    m = day.month - 1
    wet = u1 < clim["rain_days"][m]
    tmax = round(clim["tmax"][m] + (u3 - 0.5) * 6 - (2 if wet else 0), 1)
    tmin = round(min(clim["tmin"][m] + (u2 - 0.5) * 4, tmax - 2), 1)
    cold = tmax <= 1.5  # precipitation falls as snow
    if wet:
        prob = 55 + int(u2 * 41)
        mm = round(0.5 + u3 * 14, 1)
        code = (73 if cold else 61) if u3 < 0.4 else ((75 if cold else 63) if u3 < 0.8 else (85 if cold else 81))
    else:
        prob = int(u2 * 36)
        mm = 0.0 if prob < 25 else 0.2
        code = 0 if u3 < 0.3 else (1 if u3 < 0.55 else (2 if u3 < 0.8 else 3))
    return {"prob": prob, "mm": mm, "code": code, "tmax": tmax, "tmin": tmin}


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(QueryWeather())
