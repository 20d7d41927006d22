"""Entry point ``iot_mqtt.runtime``: deployment start-up for MQTT.

When the deployment starts, the hub is created (starting the embedded broker if
no ``url`` is configured) and the simulated default home is started on it if
``simulate_devices`` is set; the devices found through discovery are the names
this plugin gives planners (``omniact_world_names``). Everything is stopped when the deployment closes.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Optional

from omniact_sdk.plugins import hookimpl

if TYPE_CHECKING:
    from omniact_sdk.runtime import Runtime
    from omniact_sdk.world import WorldNames

log = logging.getLogger("omniact.iot_mqtt")


@hookimpl
def omniact_runtime_started(runtime: "Runtime") -> None:
    if "mqtt" not in runtime.settings:
        return  # this deployment uses no MQTT devices
    from .hub import RESOURCE_KEY, MqttHub
    from .settings import load_settings

    settings = load_settings(runtime.settings)
    hub = MqttHub.from_settings(settings)
    runtime.resources[RESOURCE_KEY] = hub  # closed by the runtime with the other resources
    if settings.simulate_devices:
        from .simulators import SimulatedHome

        if not hub.url:
            raise RuntimeError(f"MQTT broker not usable, cannot start the simulated home: {hub.last_error()}")
        home = SimulatedHome(
            hub.url, discovery_prefix=settings.discovery_prefix,
            zigbee2mqtt_base_topic=settings.zigbee2mqtt_base_topic or "zigbee2mqtt",
            username=settings.username, password=settings.resolved_password(), ca_file=settings.ca_file,
        ).start()
        runtime.resources["iot_mqtt.simulated_home"] = home
        runtime.on_close(home.stop)
    problem = hub.ready(settings.connect_timeout)
    if problem:
        log.warning("MQTT not ready at start-up: %s", problem)
        return
    if settings.simulate_devices:
        _await_simulated(hub, runtime.resources["iot_mqtt.simulated_home"], settings.connect_timeout)


@hookimpl
def omniact_world_names(runtime: "Runtime") -> Optional["WorldNames"]:
    """The devices found through discovery, all together and per kind."""
    from omniact_sdk.world import WorldNames

    from .hub import RESOURCE_KEY

    hub = runtime.resources.get(RESOURCE_KEY)
    if hub is None:
        return None
    names = WorldNames()
    for spec in hub.devices():
        label = "|".join(dict.fromkeys(l.lower() for l in spec.labels()))
        # Per kind as well ("light_devices"): a light skill must not be offered the audio player.
        names.extend({"devices": [label], f"{spec.kind}_devices": [label]})
        choices = spec.capabilities.get("options")
        if isinstance(choices, list) and choices:
            # "device=opt;opt": what a select device accepts, so a planner can ask instead of guessing.
            names.get("options").extend(f"{name}=" + ";".join(str(c) for c in choices)
                                        for name in dict.fromkeys(l.lower() for l in spec.labels()))
    return names if names.keys() else None


def _await_simulated(hub: object, home: object, timeout: float) -> None:
    """The simulated home publishes while the hub syncs: wait (bounded) until every
    simulated device is discovered, so that the names a planner sees do not depend
    on which announcement won the race."""
    import time

    want = len(getattr(home, "devices", ()))
    deadline = time.monotonic() + timeout
    while len(hub.devices()) < want and time.monotonic() < deadline:  # type: ignore[attr-defined]
        time.sleep(0.02)
        hub.ready(max(0.0, deadline - time.monotonic()))  # type: ignore[attr-defined]
