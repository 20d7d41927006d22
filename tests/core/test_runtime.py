"""Runtime start/stop order, clean-up on failure, world names, components."""

from __future__ import annotations

import pytest

from omniact_sdk.config import parse_deployment
from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import Camera, LifecycleState
from omniact_sdk.plugins import PluginHost, hookimpl
from omniact_sdk.runtime import Runtime, StartupError
from omniact_sdk.world import WorldNames

EVENTS: list[str] = []


class GoodCam(Camera):
    def _on_configure(self):
        EVENTS.append(f"configure {self.name}")

    def _do_read(self): ...


class BadCam(GoodCam):
    def _on_activate(self):
        raise ConnectionError("cable unplugged")


class Plugin:
    @hookimpl
    def omniact_register_drivers(self, register):
        register("t.good", GoodCam)
        register("t.bad", BadCam)

    @hookimpl
    def omniact_runtime_started(self, runtime):
        EVENTS.append("started")
        runtime.on_close(lambda: EVENTS.append("closer 1"))
        runtime.on_close(lambda: EVENTS.append("closer 2"))

    @hookimpl
    def omniact_world_names(self, runtime):
        return WorldNames(places=["lab"])

    @hookimpl
    def omniact_runtime_stopping(self, runtime):
        EVENTS.append("stopping")


def _runtime(text: str) -> Runtime:
    host = PluginHost(autoload=False, environ={})
    host.register(Plugin(), name="t")
    return Runtime(parse_deployment(text), host=host)


def test_start_and_stop_order():
    EVENTS.clear()
    rt = _runtime('[devices.cam]\ndriver = "t.good"')
    with rt:
        assert rt.devices["cam"].state is LifecycleState.ACTIVE
        assert rt.world_names() == {"places": ["lab"]}
    assert EVENTS == ["configure cam", "started", "stopping", "closer 2", "closer 1"]
    assert rt.devices["cam"].state is LifecycleState.FINALIZED


def test_failed_device_stops_what_started():
    EVENTS.clear()
    rt = _runtime('[devices.a]\ndriver = "t.good"\n[devices.b]\ndriver = "t.bad"')
    with pytest.raises(StartupError, match="device 'b'.*cable unplugged"):
        rt.start()
    assert rt.devices["a"].state is LifecycleState.FINALIZED
    assert "started" not in EVENTS


def test_settings_world_replaces_plugin_names():
    rt = _runtime('[settings.world]\nplaces = ["garage"]')
    with rt:
        assert rt.world_names()["places"] == ["garage"]
    with pytest.raises(ConfigError, match="settings.world.places"):
        _runtime('[settings.world]\nplaces = "garage"').world_names()


def test_unknown_planner_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown planner 'oracle'"):
        _runtime('[planner]\nname = "oracle"').make_planner()


def test_context_shares_devices_settings_resources():
    with _runtime('[devices.cam]\ndriver = "t.good"\n[settings.x]\ny = 1') as rt:
        ctx = rt.context()
        ctx.resource("k", lambda: 42)
        assert rt.resources["k"] == 42 and ctx.settings["x"] == {"y": 1} and "cam" in ctx.devices


def test_added_names_lend_aliases_without_duplicates():
    names = WorldNames(objects=["bowl 1|bowl_1|bowl", "bowl 2|bowl_2|bowl", "cup"])
    names.lend_aliases({"objects": ["bowl", "cup|mug", "umbrella"], "places": ["entrance|entrance area"]})
    assert names.objects == ["bowl 1|bowl_1|bowl", "bowl 2|bowl_2|bowl", "cup|mug", "umbrella"]
    assert names.places == ["entrance|entrance area"]


def test_plugin_names_combine_then_added_names_then_settings():
    class Other:
        @hookimpl
        def omniact_world_names(self, runtime):
            return {"places": ["lab", "kitchen"], "light_devices": ["desk lamp"]}

    rt = _runtime('[settings.world]\nobjects = ["cup"]')
    rt.host.register(Other(), name="t.other")
    rt.add_world_names({"places": ["kitchen|galley"]})
    with rt:
        assert rt.world_names() == {"places": ["lab", "kitchen|galley"], "objects": ["cup"],
                                    "light_devices": ["desk lamp"]}

