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
    if settings.simulate_devices:
        _await_simulated(hub, runtime.resources["iot_mqtt.simulated_home"], settings.connect_timeout)
    names = runtime.world.setdefault("devices", [])
    options = runtime.world.setdefault("options", [])
    for spec in hub.devices():
        label = "|".join(dict.fromkeys(l.lower() for l in spec.labels()))
        if label not in names:
            names.append(label)
        # Per kind as well ("light_devices"): a light skill must not be offered the audio player.
        by_kind = runtime.world.setdefault(f"{spec.kind}_devices", [])
        if label not in by_kind:
            by_kind.append(label)
        choices = spec.capabilities.get("options")
        if isinstance(choices, list) and choices:
            # "device=opt;opt": what a select device accepts, so a planner can ask instead of guessing.
            for name in dict.fromkeys(l.lower() for l in spec.labels()):
                options.append(f"{name}=" + ";".join(str(c) for c in choices))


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
