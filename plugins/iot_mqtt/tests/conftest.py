"""Fixtures: a real Mosquitto broker (the one scripts/test.sh started, or our
own on a free loopback port), the simulated home, and a skill context."""

from __future__ import annotations

import importlib.util
import os
import sys
import uuid
from pathlib import Path
from typing import Any, Callable, Iterator

import pytest

from omniact_iot_mqtt.mosquitto import MosquittoBroker, mosquitto_binary
from omniact_iot_mqtt.simulators import SimulatedHome, default_devices
from omniact_sdk.actions import SkillResult
from omniact_sdk.skills import SkillContext

# The fixture firmware (tests/firmware.py) as module "iot_mqtt_firmware": with
# --import-mode=importlib a test folder is not on sys.path.
_spec = importlib.util.spec_from_file_location("iot_mqtt_firmware", Path(__file__).with_name("firmware.py"))
assert _spec is not None and _spec.loader is not None
firmware = sys.modules.setdefault("iot_mqtt_firmware", importlib.util.module_from_spec(_spec))
if not hasattr(firmware, "Firmware"):
    _spec.loader.exec_module(firmware)

NO_MOSQUITTO = "mosquitto is not installed (apt-get install mosquitto); MQTT tests need a real broker"


def need_mosquitto() -> None:
    if mosquitto_binary() is None:
        pytest.skip(NO_MOSQUITTO)


@pytest.fixture(scope="session")
def broker_url() -> Iterator[str]:
    url = os.environ.get("OMNIACT_TEST_MQTT_URL")
    if url:
        yield url
        return
    need_mosquitto()
    with MosquittoBroker() as broker:
        yield broker.url


@pytest.fixture
def topics() -> dict[str, str]:
    """Per-test discovery prefix and Zigbee2MQTT base, so tests sharing one
    broker never see each other's retained announcements."""
    tag = uuid.uuid4().hex[:8]
    return {"discovery_prefix": f"ha_{tag}", "zigbee2mqtt_base_topic": f"z2m_{tag}"}



def make_settings(url: str, topics: dict[str, str], **extra: Any) -> dict[str, Any]:
    return {"mqtt": {"url": url, "command_timeout": 1.0, "tasmota_discovery_prefix": firmware.tasmota_prefix(topics),
                     **topics, **extra}}


@pytest.fixture
def settings_for() -> Callable[..., dict[str, Any]]:
    """``settings_for(url, topics, **extra)``: a deployment ``[settings]`` table."""
    return make_settings


@pytest.fixture
def own_broker() -> Iterator[MosquittoBroker]:
    """A Mosquitto of this test's own, to kill and restart."""
    need_mosquitto()
    broker = MosquittoBroker().start()
    try:
        yield broker
    finally:
        broker.cleanup()


@pytest.fixture
def home(broker_url: str, topics: dict[str, str]) -> Iterator[SimulatedHome]:
    h = SimulatedHome(broker_url, default_devices(), discovery_prefix=topics["discovery_prefix"],
                      zigbee2mqtt_base_topic=topics["zigbee2mqtt_base_topic"]).start()
    try:
        yield h
    finally:
        h.stop()


@pytest.fixture
def make_ctx() -> Iterator[Callable[..., SkillContext]]:
    made: list[SkillContext] = []

    def make(settings: dict[str, Any]) -> SkillContext:
        ctx = SkillContext(settings=settings)
        made.append(ctx)
        return ctx

    yield make
    for ctx in made:
        hub = ctx.resources.get("iot_mqtt.client")
        if hub is not None:
            hub.close()


@pytest.fixture
def ctx(broker_url: str, topics: dict[str, str], home: SimulatedHome,
        make_ctx: Callable[..., SkillContext]) -> SkillContext:
    return make_ctx(make_settings(broker_url, topics))


@pytest.fixture
def registry(make_plugin_host: Callable[..., Any]) -> Any:
    return make_plugin_host("iot_mqtt.*").skills()


@pytest.fixture
def call(registry: Any) -> Callable[..., SkillResult]:
    """``call(ctx, "control_light", device=..., ...)``: validate like a planner
    step, then execute."""

    def run(context: SkillContext, name: str, **params: Any) -> SkillResult:
        step = registry.validate_step({"next_step": {"action": name, "parameters": params}})
        bound = step.calls[0]
        return bound.skill.execute(bound.params, context)

    return run
