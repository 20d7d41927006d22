"""A zero-setup MQTT broker for demos: amqtt (pure Python) running in a
background thread of this process. Production and CI use Mosquitto.

    with EmbeddedBroker() as broker:          # a free loopback port
        SimulatedHome(broker.url).start()
"""

from __future__ import annotations

import asyncio
import logging
import threading
from typing import Any, Optional

from omniact_sdk.errors import require

from .mosquitto import free_port

log = logging.getLogger("omniact.iot_mqtt.embedded")


class EmbeddedBroker:
    """An amqtt broker on ``127.0.0.1:port`` (``port=0``: any free one)."""

    def __init__(self, port: int = 0, host: str = "127.0.0.1") -> None:
        self.host = host
        self.port = port or free_port()
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._thread: Optional[threading.Thread] = None
        self._broker: Any = None
        self._started = threading.Event()
        self._error: Optional[BaseException] = None

    @property
    def url(self) -> str:
        return f"mqtt://{self.host}:{self.port}"

    def start(self, timeout: float = 10.0) -> "EmbeddedBroker":
        broker_mod = require("amqtt.broker", distribution="omniact-iot-mqtt", extra="embedded")
        # amqtt logs protocol chatter (e.g. late PUBACKs from a client that is shutting down) as warnings.
        logging.getLogger("amqtt").setLevel(logging.ERROR)
        config = {
            "listeners": {"default": {"type": "tcp", "bind": f"{self.host}:{self.port}"}},
            "plugins": {"amqtt.plugins.authentication.AnonymousAuthPlugin": {"allow_anonymous": True}},
        }

        def serve() -> None:
            loop = asyncio.new_event_loop()
            self._loop = loop
            asyncio.set_event_loop(loop)
            loop.set_exception_handler(_quiet_amqtt_races)

            async def boot() -> None:
                self._broker = broker_mod.Broker(config)
                await self._broker.start()

            try:
                loop.run_until_complete(boot())
            except BaseException as exc:  # reported to the starting thread
                self._error = exc
                self._started.set()
                loop.close()
                return
            self._started.set()
            loop.run_forever()
            # amqtt leaves background tasks behind; finish them before closing the loop
            pending = asyncio.all_tasks(loop)
            for task in pending:
                task.cancel()
            loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            loop.run_until_complete(loop.shutdown_asyncgens())
            loop.close()

        self._thread = threading.Thread(target=serve, name="omniact-embedded-broker", daemon=True)
        self._thread.start()
        if not self._started.wait(timeout):
            raise TimeoutError(f"embedded MQTT broker did not start on {self.url} within {timeout:g} s")
        if self._error is not None:
            raise RuntimeError(f"embedded MQTT broker could not start on {self.url}: {self._error}") from self._error
        log.info("embedded MQTT broker (amqtt) listening on %s", self.url)
        return self

    def stop(self, timeout: float = 5.0) -> None:
        loop, broker = self._loop, self._broker
        if loop is None or broker is None or not loop.is_running():
            return
        fut = asyncio.run_coroutine_threadsafe(broker.shutdown(), loop)
        try:
            fut.result(timeout)
        except Exception as exc:  # shutting down anyway
            log.debug("embedded broker shutdown: %s", exc)
        loop.call_soon_threadsafe(loop.stop)
        if self._thread is not None:
            self._thread.join(timeout)
        self._broker = self._loop = None

    def __enter__(self) -> "EmbeddedBroker":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _quiet_amqtt_races(loop: "asyncio.AbstractEventLoop", context: dict) -> None:
    # amqtt 0.12 iterates its subscription dict while other sessions change it
    # ("dictionary changed size during iteration") when many clients disconnect
    # at once; the session is over anyway. Anything else is reported as usual.
    exc = context.get("exception")
    if isinstance(exc, RuntimeError) and "changed size during iteration" in str(exc):
        return
    loop.default_exception_handler(context)
