"""A plugin provides the monitor calibration through a firstresult hook; any
monitor whose factory takes ``calibration`` gets it, unless the deployment
gives its own."""

from __future__ import annotations

from typing import Any

from omniact_sdk import hookimpl
from omniact_sdk.config import parse_deployment
from omniact_sdk.plugins import PluginHost
from omniact_sdk.runtime import Runtime


class Provider:
    @hookimpl
    def omniact_monitor_calibration(self, runtime: Any) -> Any:
        return {"from": "plugin"}

    @hookimpl
    def omniact_register_monitors(self, register: Any) -> None:
        register("takes", lambda calibration=None, **kw: ("takes", calibration, kw))
        register("ignores", lambda **kw: ("ignores", kw))


class Silent:
    @hookimpl
    def omniact_monitor_calibration(self, runtime: Any) -> Any:
        return None


def _runtime(monitor: dict[str, Any]) -> Runtime:
    host = PluginHost(autoload=False)
    host.register(Silent(), name="test.silent")  # a None answer does not stop the search
    host.register(Provider(), name="test.provider")
    return Runtime(parse_deployment({"monitor": monitor}), host=host)


def test_a_monitor_that_takes_a_calibration_gets_the_plugins():
    with _runtime({"name": "takes"}) as rt:
        assert rt.monitor_calibration() == {"from": "plugin"}
        assert rt.make_monitor() == ("takes", {"from": "plugin"}, {})


def test_the_deployments_own_calibration_wins():
    with _runtime({"name": "takes", "options": {"calibration": {"from": "file"}}}) as rt:
        assert rt.make_monitor()[1] == {"from": "file"}


def test_a_monitor_without_the_parameter_gets_none():
    with _runtime({"name": "ignores"}) as rt:
        assert rt.make_monitor() == ("ignores", {})
