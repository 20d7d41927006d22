"""Deployment files: validation with errors that point at the offending key."""

from __future__ import annotations

import pytest

from omniact_sdk.config import load_deployment, parse_deployment, section
from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import MobileBase
from omniact_sdk.plugins import PluginHost, hookimpl
from omniact_sdk.runtime import build_devices, plugin_host
from pydantic import BaseModel


class FakeBase(MobileBase):
    def _do_go_to(self, name, pose): ...
    def _do_cancel(self): ...
    def _do_status(self): ...


class DriverPlugin:
    @hookimpl
    def omniact_register_drivers(self, register):
        register("fake.base", FakeBase)


def _host():
    host = PluginHost(autoload=False, environ={})
    host.register(DriverPlugin(), name="fake")
    return host


def test_default_deployment_is_valid():
    dep = load_deployment(None)
    assert dep.planner.name == "intent" and dep.memory.budget_tokens == 4000


def test_devices_are_built_with_validated_config(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text('''
[devices.robot]
driver = "fake.base"
config = { locations = { entrance = { x = 1.0, y = 2.0 } }, max_speed = 0.4 }
''')
    devices = build_devices(load_deployment(path), _host())
    assert devices["robot"].config.max_speed == 0.4
    assert devices["robot"].name == "robot"


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("[devices.robot]\ndriver = 'fake.base'\nconfig = { max_sped = 1 }", "devices.robot.config.max_sped: unknown key"),
        ("[devices.robot]\ndriver = 'fake.base'\nconfig = { max_speed = -1 }", "devices.robot.config.max_speed"),
        ("[devices.robot]\ndriver = 'nope.arm'", "devices.robot.driver: unknown driver 'nope.arm'; known: fake.base"),
    ],
)
def test_device_errors_name_the_key(text, fragment):
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.").replace("(", r"\(")):
        build_devices(parse_deployment(text), _host())


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("[plugins]\nblok = ['x']", "plugins.blok: unknown key"),
        ("[memory]\nbudget_tokens = 3", "memory.budget_tokens"),
        ("devices = 3", "devices"),
        ("this is = not toml", "not valid TOML"),
    ],
)
def test_file_errors_name_the_key(text, fragment):
    with pytest.raises(ConfigError, match=fragment):
        parse_deployment(text, source="d.toml")


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_deployment(tmp_path / "missing.toml")


def test_settings_sections_validate_with_the_plugins_model():
    class Mqtt(BaseModel):
        model_config = {"extra": "forbid"}
        url: str

    dep = parse_deployment('[settings.mqtt]\nurl = "mqtt://127.0.0.1:1883"')
    assert section(dep.settings, "mqtt", Mqtt).url.startswith("mqtt://")
    with pytest.raises(ConfigError, match="settings.mqtt.port: unknown key"):
        section({"mqtt": {"url": "x", "port": 1}}, "mqtt", Mqtt)


def test_plugins_section_drives_the_host():
    dep = parse_deployment('[plugins]\nblock = ["web_tools.*"]\nstrict = true')
    host = plugin_host(dep, environ={})
    assert host.is_blocked("web_tools.geocode") and host.strict
