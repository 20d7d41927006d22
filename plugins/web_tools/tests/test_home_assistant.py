"""home_state against a real Home Assistant (PyPI, its own venv) on loopback,
with the demo integration and onboarding by API; and the simulated household's
MQTT discovery payloads on a real Mosquitto, read back as Home Assistant entities.

Home Assistant is heavy (about 3 minutes and 480 MB to install): ``scripts/setup.sh``
installs it once into ``.venv-ha`` (``OMNIACT_SKIP_HA=1`` leaves it out). The module
is skipped unless a Python with ``homeassistant`` is found (``OMNIACT_HA_PYTHON``,
or ``.venv-ha/bin/python`` in the repository); docs/web_tools.md has the command.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Iterator
from urllib.parse import urlsplit

import pytest

from omniact_sdk.actions import ResultCode

REPO = Path(__file__).resolve().parents[3]
HA_PYTHON = os.environ.get("OMNIACT_HA_PYTHON") or str(REPO / ".venv-ha" / "bin" / "python")
pytestmark = pytest.mark.skipif(
    not Path(HA_PYTHON).exists(),
    reason="Home Assistant is not installed (scripts/setup.sh failed to, or OMNIACT_SKIP_HA=1): "
           ".venv/bin/python -m omniact_web_tools.testing.home_assistant install .venv-ha "
           "(about 3 min, 480 MB), or set OMNIACT_HA_PYTHON")


@pytest.fixture(scope="module")
def ha(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    from omniact_web_tools.testing.home_assistant import running

    for server in running(HA_PYTHON, tmp_path_factory.mktemp("ha")):
        yield server


def _settings(ha: Any) -> dict[str, Any]:
    return {"provider": "http", "retries": 0, "timeout_s": 10, "home_state": {"base_url": ha.url, "api_key": ha.token}}


def test_demo_entities_by_id_and_by_friendly_name(ha, call) -> None:
    r = call("home_state", {"entity_id": "light.bed_light"}, _settings(ha))
    assert r.code is ResultCode.OK, r.message
    assert r.data["friendly_name"] == "Bed Light" and r.data["state"] in ("on", "off")
    r = call("home_state", {"entity_id": "ceiling lights"}, _settings(ha))
    assert (r.code, r.data["entity_id"]) == (ResultCode.OK, "light.ceiling_lights"), r.message
    r = call("home_state", {"entity_id": "light.garage"}, _settings(ha))
    assert (r.code, r.data["reason"]) == (ResultCode.NOT_FOUND, "not_found")


def test_a_button_never_pressed_is_unknown_not_offline(ha, call) -> None:
    r = call("home_state", {"entity_id": "button.push"}, _settings(ha))
    assert (r.code, r.data["state"]) == (ResultCode.OK, "unknown"), r.message
    assert r.message == "Push has no state yet."


def test_a_wrong_token_is_rejected(ha, call) -> None:
    settings = _settings(ha)
    settings["home_state"]["api_key"] = "not-a-token"
    r = call("home_state", {"entity_id": "light.bed_light"}, settings)
    assert (r.code, r.data["reason"]) == (ResultCode.REJECTED, "auth")


def _wait_states(ha: Any, wanted: set[str], timeout: float = 30) -> dict[str, Any]:
    end = time.monotonic() + timeout
    states: dict[str, Any] = {}
    while time.monotonic() < end:
        states = {s["entity_id"]: s for s in ha.api("GET", "/api/states")}
        if wanted <= set(states):
            break
        time.sleep(0.3)
    return states


def test_simulated_household_discovery_becomes_entities(ha, call) -> None:
    url = os.environ.get("OMNIACT_TEST_MQTT_URL")
    if not url:
        pytest.skip("no Mosquitto: run through scripts/test.sh")
    from omniact_iot_mqtt.simulators import SimulatedHome

    broker = urlsplit(url)
    ha.add_mqtt(broker.hostname, broker.port)
    supported = {"climate.air_conditioner", "select.home_mode", "select.water_heater_target_temperature"}
    lights = {"light.living_room_light", "light.entrance_light"}
    with SimulatedHome(url):
        states = _wait_states(ha, supported | lights)
        assert supported <= set(states), sorted(e for e in states if e.split(".")[0] in ("climate", "select"))
        assert states["select.home_mode"]["state"] == "home"
        r = call("home_state", {"entity_id": "Air Conditioner"}, _settings(ha))
        assert (r.code, r.data["entity_id"]) == (ResultCode.OK, "climate.air_conditioner"), r.message
        errors = ha.log_lines()  # while the household runs (its shutdown is not under test here)
    # Known, documented: MQTT discovery has no media_player platform, so the audio
    # player never becomes an entity ("Integration media_player is not supported").
    assert "media_player.audio_player" not in states
    old = tuple(int(x) for x in ha.version.split(".")[:2]) < (2025, 3)
    if old:
        # Before 2025.3 a JSON light with supported_color_modes also needed the removed
        # "color_mode: true" flag: the simulated lights are refused, and that is the only error.
        assert not lights & set(states)
        assert len(errors) == 2 and all("group of inclusion 'color_mode'" in line for line in errors), errors
        pytest.xfail(f"Home Assistant {ha.version} refuses the simulated lights (needs >= 2025.3, Python >= 3.13)")
    assert lights <= set(states) and not errors, errors
