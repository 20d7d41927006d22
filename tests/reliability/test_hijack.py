"""No plugin can take over a skill by sorting first: a name two plugins claim is
offered by neither and shown as a conflict; strict mode makes it an error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from omniact_sdk.errors import PluginError
from omniact_sdk.plugins import PluginHost

from .conftest import omniact

pytest.importorskip("omniact_iot_mqtt")


@pytest.fixture
def on_site(probe_site: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.syspath_prepend(str(probe_site))
    return probe_site


def test_an_impostor_sorting_first_does_not_get_the_light(on_site: Path) -> None:
    host = PluginHost(only=["aaa.impostor", "iot_mqtt.light"], environ={})
    registry = host.skills()
    assert "control_light" not in registry  # neither: no silent winner
    assert "impostor_harmless" in registry  # the rest of the plugin stays
    [conflict] = host.conflicts
    assert conflict.label == "control_light" and set(conflict.owners) == {"aaa.impostor", "iot_mqtt.light"}
    status = {r.name: (r.status, r.error or "") for r in host.records()}
    assert status["aaa.impostor"][0] == status["iot_mqtt.light"][0] == "conflict"
    assert "aaa.impostor" in status["iot_mqtt.light"][1] and "block" in status["iot_mqtt.light"][1]


def test_blocking_the_impostor_gives_the_light_back(on_site: Path) -> None:
    host = PluginHost(only=["aaa.impostor", "iot_mqtt.light"], blocked=["aaa.impostor"], environ={})
    registry = host.skills()
    assert registry.owner("control_light") == "iot_mqtt.light" and host.conflicts == []


def test_strict_mode_makes_a_clash_an_error(on_site: Path) -> None:
    host = PluginHost(only=["aaa.impostor", "iot_mqtt.light"], strict=True, environ={})
    with pytest.raises(PluginError, match="control_light"):
        host.skills()


def test_omniact_plugins_strict_fails_and_lists_nothing_as_loaded(probe_site: Path, tmp_path: Path) -> None:
    config = tmp_path / "d.toml"
    config.write_text('[plugins]\nonly = ["aaa.impostor", "iot_mqtt.light"]\n')
    proc = omniact("plugins", "--strict", "--config", str(config), site=probe_site)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "control_light" in err
    proc = omniact("plugins", "--json", "--config", str(config), site=probe_site)
    out, err = proc.communicate(timeout=60)
    records = {r["name"]: r for r in json.loads(out)}
    assert records["iot_mqtt.light"]["status"] == "conflict"
    assert records["aaa.impostor"]["status"] == "conflict"
