"""The VLM tier against a real HTTP server process on loopback."""

from __future__ import annotations

import base64
import json
import time
import urllib.request
from typing import Any

import pytest

from omniact_sdk.monitors.base import MonitorError, WatchTask
from omniact_sdk.monitors.vlm import VLMMonitor, achieved_from_verdict

TASK = WatchTask("pick_and_place", {"item_name": "pillbox", "source": "tray", "target": "basket"})


def last_request(url: str) -> dict[str, Any]:
    with urllib.request.urlopen(url.rsplit("/v1", 1)[0] + "/last", timeout=5) as r:
        return json.loads(r.read())


@pytest.mark.parametrize("model", ["good", "fenced"])
def test_good_json_becomes_a_verdict(vlm_url: str, frames: dict[str, Any], model: str) -> None:
    mon = VLMMonitor(base_url=vlm_url, model=model, timeout=5)
    ver = mon.verify(TASK, frames["before"], frames["during"], frames["after"])
    assert ver.achieved is True and ver.verdict.confidence == "high"
    assert ver.verdict.objects_moved_or_removed[0].to == "basket"
    assert "bottle is still in the tray" in ver.verdict.state_update


def test_request_is_jpeg_frames_in_time_order_without_the_command(vlm_url: str, frames: dict[str, Any]) -> None:
    VLMMonitor(base_url=vlm_url, model="good", timeout=5).verify(TASK, frames["before"], frames["during"], frames["after"])
    body = last_request(vlm_url)
    system, user = body["messages"]
    parts = user["content"]
    urls = [p["image_url"]["url"] for p in parts if p["type"] == "image_url"]
    assert len(urls) == 3 and all(u.startswith("data:image/jpeg;base64,") for u in urls)
    assert base64.b64decode(urls[0].split(",", 1)[1])[:2] == b"\xff\xd8"  # a real JPEG
    assert "BEFORE" in parts[0]["text"] and parts[0]["text"].index("BEFORE") < parts[0]["text"].index("AFTER")
    everything = json.dumps(body["messages"]).lower()
    assert "basket" not in everything and "pillbox" not in everything  # the model is not told the command
    assert "objects_moved_or_removed" in system["content"] and body["response_format"]["type"] == "json_object"


@pytest.mark.parametrize("model,why", [("bad", "holds no JSON object"), ("wrong", "does not match the verdict schema")])
def test_bad_answers_are_reported(vlm_url: str, frames: dict[str, Any], model: str, why: str) -> None:
    mon = VLMMonitor(base_url=vlm_url, model=model, timeout=5)
    with pytest.raises(MonitorError, match=why):
        mon.verify(TASK, frames["before"], frames["during"], frames["after"])


def test_timeout_is_reported_in_time(vlm_url: str, frames: dict[str, Any]) -> None:
    mon = VLMMonitor(base_url=vlm_url, model="slow", timeout=0.5)
    t0 = time.monotonic()
    with pytest.raises(MonitorError, match="within 0.5 s"):
        mon.verify(TASK, frames["before"], frames["during"], frames["after"])
    assert time.monotonic() - t0 < 3.0


def test_unreachable_endpoint_is_reported(frames: dict[str, Any]) -> None:
    mon = VLMMonitor(base_url="http://127.0.0.1:9/v1", model="good", timeout=1)
    with pytest.raises(MonitorError, match="no usable answer"):
        mon.verify(TASK, frames["before"], [], frames["after"])


def test_cascade_keeps_the_pixel_verdict_when_the_vlm_fails(vlm_url: str, frames: dict[str, Any]) -> None:
    from omniact_sdk.monitors.base import Monitor, Verification
    from omniact_sdk.monitors.cascade import CascadeMonitor
    from omniact_sdk.monitors.verdict import Verdict

    class Pixels(Monitor):
        name = "pixels"

        def begin(self, task: Any, before: Any) -> Any:
            raise AssertionError

        def verify(self, task: Any, before: Any, during: Any, after: Any) -> Verification:
            return Verification("pixels", Verdict(state_update="pixels say moved", confidence="medium"), True)

    broken = CascadeMonitor(Pixels(), VLMMonitor(base_url=vlm_url, model="bad", timeout=5))
    ver = broken.verify(TASK, frames["before"], [], frames["after"])
    assert ver.achieved is True and "VLM confirmation failed" in ver.verdict.scene_change_notes[-1]
    agreeing = CascadeMonitor(Pixels(), VLMMonitor(base_url=vlm_url, model="good", timeout=5))
    ver = agreeing.verify(TASK, frames["before"], [], frames["after"])
    assert ver.achieved is True and ver.details["vlm_achieved"] is True
    assert ver.verdict.state_update.startswith("The pillbox moved")  # the richer VLM text reaches the planner


def test_achieved_matches_the_call_outside_the_model() -> None:
    from omniact_sdk.monitors.verdict import parse_verdict

    moved_elsewhere = parse_verdict(json.dumps({"objects_moved_or_removed": [
        {"object": "pillbox", "from": "tray", "to": "the floor", "evidence": "fell"}], "state_update": "fell"}))
    assert achieved_from_verdict(moved_elsewhere, TASK) is False
    unchanged = parse_verdict(json.dumps({"observed_changes": ["no meaningful visible change"],
                                          "objects_remaining": ["pillbox: in the tray"]}))
    assert achieved_from_verdict(unchanged, TASK) is False
