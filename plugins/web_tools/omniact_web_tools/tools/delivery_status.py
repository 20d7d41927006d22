"""``delivery_status(tracking_number)``: parcel tracking through an
AfterShip-style API (``GET <api_path>?tracking_numbers=...``), or offline data."""

from __future__ import annotations

from datetime import date

from typing import Any, Callable, Optional

from pydantic import Field

from omniact_sdk.actions import ResultCode
from omniact_sdk.errors import SkillFailure
from omniact_sdk.plugins import hookimpl
from omniact_sdk.skills import Skill, SkillParams

from ..base import ResultModel, ToolEnv, WebTool, WireModel, parse_wire
from ..offline import normalize
from ..settings import ToolSettings, UrlStr
from ..spoken import spoken_day

# AfterShip's status tags, in words.
STATUS_TEXT = {
    "Pending": "waiting for the carrier's first scan",
    "InfoReceived": "the carrier has the shipping information",
    "InTransit": "in transit",
    "OutForDelivery": "out for delivery",
    "AttemptFail": "a delivery attempt failed",
    "Delivered": "delivered",
    "AvailableForPickup": "ready for pick-up",
    "Exception": "held up: delivery exception",
    "Expired": "tracking expired",
}


class Params(SkillParams):
    tracking_number: str = Field(min_length=4, max_length=40, pattern=r"^[A-Za-z0-9-]+$",
                                 description="The parcel's tracking number.")


class Event(ResultModel):
    time: Optional[str]
    location: Optional[str]
    message: str


class Result(ResultModel):
    tracking_number: str
    carrier: str
    status: str
    status_text: str
    delivered: bool
    expected_delivery: Optional[str]
    events: list[Event]


class Settings(ToolSettings):
    base_url: Optional[UrlStr] = "https://api.aftership.com"
    api_path: str = Field(default="/tracking/2024-10/trackings", pattern=r"^/[A-Za-z0-9_./-]*$")
    api_key_header: str = Field(default="as-api-key", pattern=r"^[A-Za-z0-9-]+$")
    max_events: int = Field(default=10, ge=1, le=100)


class _Checkpoint(WireModel):
    checkpoint_time: Optional[str] = None
    location: Optional[str] = None
    city: Optional[str] = None
    message: str = ""


class _Estimate(WireModel):
    estimated_delivery_date: Optional[str] = None


class _Tracking(WireModel):
    tracking_number: str
    slug: str = ""
    tag: str
    expected_delivery: Optional[str] = None
    courier_estimated_delivery_date: Optional[_Estimate] = None
    checkpoints: list[_Checkpoint] = []


class _Data(WireModel):
    trackings: list[_Tracking]


class _Envelope(WireModel):
    data: _Data


def _result(number: str, carrier: str, tag: str, expected: Optional[str], events: list[Event],
            limit: int) -> Result:
    return Result(tracking_number=number, carrier=carrier, status=tag, status_text=STATUS_TEXT.get(tag, tag),
                  delivered=tag == "Delivered", expected_delivery=expected, events=events[:limit])


class DeliveryStatus(WebTool):
    """Where a parcel is: status (in transit, out for delivery, delivered, ...),
    expected delivery date and the latest tracking events."""

    name = "delivery_status"
    informational = True
    Params = Params
    Result = Result
    Settings = Settings
    service = "aftership"
    examples = (
        'where is my package <AB12345>',
        'track parcel <1Z999>',
        'has my delivery arrived yet',
        "what's the status of my order <XY123>",
        'when will my parcel come',
        'check the shipping status of tracking number <123456>',
    )
    sentences = (
        "(where is|track) [my] (parcel|package|delivery) {tracking_number}",
        "(check|what is) the (delivery|shipping|tracking) status (of|for) {tracking_number}",
        "(has|did) [my] (parcel|package) {tracking_number} (arrive|arrived|been delivered)",
    )

    def online(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        key = env.api_key()
        headers = {s.api_key_header: key} if key else {}
        resp = env.http().get(f"{env.url()}{s.api_path}", params={"tracking_numbers": params.tracking_number},
                              headers=headers)
        wire = parse_wire(_Envelope, resp.json(), "tracking API")
        wanted = params.tracking_number.upper()
        match = next((t for t in wire.data.trackings if t.tracking_number.upper() == wanted), None)
        if match is None:
            raise SkillFailure(ResultCode.NOT_FOUND, f"no parcel with tracking number {params.tracking_number}",
                            reason="not_found")
        expected = match.expected_delivery or (match.courier_estimated_delivery_date.estimated_delivery_date
                                               if match.courier_estimated_delivery_date else None)
        cps = sorted(match.checkpoints, key=lambda c: c.checkpoint_time or "", reverse=True)
        events = [Event(time=c.checkpoint_time, location=c.location or c.city, message=c.message) for c in cps]
        return _result(match.tracking_number, match.slug, match.tag, expected, events, s.max_events)

    def offline(self, params: Params, env: ToolEnv) -> Result:
        s: Settings = env.settings  # type: ignore[assignment]
        parcels = {normalize(p["tracking_number"]): p for p in env.data("parcels")["parcels"]}
        p = parcels.get(normalize(params.tracking_number))
        if p is None:
            raise SkillFailure(ResultCode.NOT_FOUND, f"no parcel with tracking number {params.tracking_number} "
                            f"(offline data knows {len(parcels)} parcels)", reason="not_found")
        events = [Event(**e) for e in p["events"]]
        return _result(p["tracking_number"], p["carrier"], p["status"], p["expected_delivery"], events, s.max_events)

    def result_message(self, result: Result) -> str:
        carrier = f" from {result.carrier.upper() if len(result.carrier) <= 3 else result.carrier.title()}" \
            if result.carrier else ""
        text = f"Parcel {result.tracking_number}{carrier} is {result.status_text}"
        if result.expected_delivery and not result.delivered:
            try:
                text += f", expected on {spoken_day(date.fromisoformat(result.expected_delivery[:10]))}"
            except ValueError:
                text += f", expected {result.expected_delivery}"
        text += "."
        if result.events:
            last = result.events[0]
            text += f" Last update: {last.message.rstrip('.')}" + (f" in {last.location}" if last.location else "") + "."
        return text


@hookimpl
def omniact_register_skills(register: Callable[[Skill], Any]) -> None:
    register(DeliveryStatus())
