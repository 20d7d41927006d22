"""Broker killed mid-run: UNAVAILABLE within the timeout, then OK again after
the broker restarts on the same port, with the same client (no restart)."""

from __future__ import annotations

import threading
import time

import pytest

from omniact_iot_mqtt.hub import MqttHub
from omniact_iot_mqtt.mosquitto import MosquittoBroker
from omniact_iot_mqtt.simulators import SimLight, SimulatedHome
from omniact_sdk.actions import ResultCode

pytestmark = pytest.mark.mqtt


def test_broker_killed_then_restarted(call, make_ctx, topics, own_broker: MosquittoBroker, settings_for):
    broker = own_broker
    home = SimulatedHome(broker.url, [SimLight("Entrance Light")], **topics).start()
    ctx = make_ctx(settings_for(broker.url, topics, reconnect_max_delay=1.0, connect_timeout=0.5))
    assert call(ctx, "control_light", device="entrance light", action="on").code is ResultCode.OK
    hub = MqttHub.from_context(ctx)

    home["entrance light"].inject("ignore")  # keep the next command waiting for its echo
    threading.Timer(0.2, broker.kill).start()
    t0 = time.monotonic()
    r = call(ctx, "control_light", device="entrance light", action="off")
    assert r.code is ResultCode.UNAVAILABLE, r.message
    assert "broker" in r.message
    assert time.monotonic() - t0 < 1.0  # noticed the loss before the 1 s command timeout

    t0 = time.monotonic()
    r = call(ctx, "control_light", device="entrance light", action="off")  # while the broker is down
    assert r.code is ResultCode.UNAVAILABLE and "broker" in r.message
    assert time.monotonic() - t0 < 0.5 + 0.3  # connect_timeout, then give up

    broker.start()  # same port
    deadline = time.monotonic() + 15
    while True:
        r = call(ctx, "control_light", device="entrance light", action="off")
        if r.code is ResultCode.OK or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert r.code is ResultCode.OK, r.message
    assert MqttHub.from_context(ctx) is hub and hub._conn is not None and hub._conn.connects == 2
    home.stop()
