"""Entry point ``iot_mqtt.runtime``: deployment start-up for MQTT.

When the deployment starts, the hub is created (starting the embedded broker if
no ``url`` is configured), the simulated default home is started on it if
``simulate_devices`` is set, and the devices found through discovery are added
to the planner's known names. Everything is stopped when the deployment closes.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from omniact_sdk.plugins import hookimpl

if TYPE_CHECKING:
    from omniact_sdk.runtime import Runtime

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
    names = runtime.world.setdefault("devices", [])
    for spec in hub.devices():
        label = "|".join(dict.fromkeys(l.lower() for l in spec.labels()))
        if label not in names:
            names.append(label)
