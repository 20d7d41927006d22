"""Device lifecycle shared by every HAL driver (after ros2_control's managed nodes).

    unconfigured --configure()--> inactive --activate()--> active
         ^                           |  ^                    |
         +-------cleanup()-----------+  +----deactivate()----+
    activate() or deactivate() raising --> error --recover()--> unconfigured
    any state --shutdown()--> finalized (terminal)

Inactive: connected, state readable, commands refused. Active: commands accepted.
Error: a transition failed half-way (motors may be half-enabled); everything but
``stop()`` and ``shutdown()`` is refused until :meth:`Device.recover` has run the
driver's ``_on_error`` (ros2_control's ``on_error``). A failing ``configure()``
leaves the device unconfigured: nothing was connected, so it can simply retry.
Drivers implement the ``_on_*`` transition callbacks and the ``_do_*`` command
methods of their interface (abstract: a driver missing one cannot be built);
the public methods here check the state first.
"""

from __future__ import annotations

import functools
import logging
import threading
from abc import ABC
from enum import Enum
from typing import Any, Callable, ClassVar, Optional, TypeVar

from pydantic import BaseModel, ConfigDict

from ..errors import OmniActError
from ..call_scope import check_may_act

__all__ = [
    "Device",
    "DeviceConfig",
    "DeviceError",
    "DeviceFaultError",
    "DeviceNotConnectedError",
    "DeviceStateError",
    "DeviceTimeoutError",
    "LifecycleState",
    "SafetyLimitError",
    "command",
    "readable",
]

log = logging.getLogger("omniact.hal")
F = TypeVar("F", bound=Callable[..., Any])


class LifecycleState(str, Enum):
    UNCONFIGURED = "unconfigured"
    INACTIVE = "inactive"
    ACTIVE = "active"
    ERROR = "error"
    FINALIZED = "finalized"


class DeviceError(OmniActError):
    """Base of HAL errors."""


class DeviceStateError(DeviceError, RuntimeError):
    """A call was made in a lifecycle state that does not allow it."""


class DeviceNotConnectedError(DeviceError, ConnectionError):
    """The device is not connected (never configured, or the link dropped)."""


class DeviceTimeoutError(DeviceError, TimeoutError):
    """The device did not answer or finish in time."""


class DeviceFaultError(DeviceError):
    """The device stopped itself (a protective stop, an emergency stop, a fault):
    motion ended short of the target; the driver's ``recover()`` says how it resumes."""


class SafetyLimitError(DeviceError, ValueError):
    """A command was refused because it breaks a configured safety limit."""


class DeviceConfig(BaseModel):
    """Base of driver configs: closed, so a misspelt key is an error, not a default;
    finite, so ``inf`` cannot stand for "no limit" and NaN cannot reach a driver."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Device(ABC):
    """Lifecycle, context management and state guards for one piece of hardware."""

    kind: ClassVar[str] = "device"
    Config: ClassVar[type[DeviceConfig]] = DeviceConfig

    def __init__(self, config: Optional[DeviceConfig] = None, *, name: str = "") -> None:
        if config is None:
            config = self.Config()
        elif not isinstance(config, self.Config):
            config = self.Config.model_validate(config if isinstance(config, dict) else config.model_dump())
        self.config = config
        self.name = name or type(self).__name__
        self._state = LifecycleState.UNCONFIGURED
        self._transition_lock = threading.RLock()
        #: The exception that put the device in the error state (None otherwise).
        self.last_error: Optional[BaseException] = None

    # -- lifecycle -------------------------------------------------------
    @property
    def state(self) -> LifecycleState:
        return self._state

    @property
    def is_active(self) -> bool:
        return self._state is LifecycleState.ACTIVE

    @property
    def in_error(self) -> bool:
        return self._state is LifecycleState.ERROR

    def _transition(self, allowed: tuple[LifecycleState, ...], target: LifecycleState,
                    callback: Callable[[], None], verb: str, *, fails_to_error: bool = False) -> None:
        with self._transition_lock:
            if self._state is target:
                return
            if self._state not in allowed:
                hint = "; call recover() first" if self._state is LifecycleState.ERROR else ""
                raise DeviceStateError(
                    f"{self.name}: cannot {verb} from state {self._state.value!r} "
                    f"(allowed from: {', '.join(s.value for s in allowed)}){hint}"
                )
            try:
                callback()
            except BaseException as exc:
                if fails_to_error:
                    # Half-done: hardware may be partly enabled, so neither old nor new state is true.
                    log.warning("%s: %s failed, now in the error state: %s", self.name, verb, exc)
                    self.last_error = exc
                    self._state = LifecycleState.ERROR
                raise
            log.debug("%s: %s -> %s", self.name, self._state.value, target.value)
            self._state = target

    def configure(self) -> "Device":
        """Connect and read the device; commands are still refused."""
        self._transition((LifecycleState.UNCONFIGURED,), LifecycleState.INACTIVE, self._on_configure, "configure")
        return self

    def activate(self) -> "Device":
        """Accept commands."""
        self._transition((LifecycleState.INACTIVE,), LifecycleState.ACTIVE, self._on_activate, "activate",
                         fails_to_error=True)
        return self

    def deactivate(self) -> "Device":
        """Stop motion and refuse further commands; stay connected."""
        self._transition((LifecycleState.ACTIVE,), LifecycleState.INACTIVE, self._on_deactivate, "deactivate",
                         fails_to_error=True)
        return self

    def recover(self) -> "Device":
        """Leave the error state: the driver's ``_on_error`` stops and disconnects
        what it can, then the device is unconfigured (configure it again). If
        ``_on_error`` raises, the device stays in the error state."""
        with self._transition_lock:
            if self._state is not LifecycleState.ERROR:
                raise DeviceStateError(f"{self.name}: recover() is for the error state; device is {self._state.value}")
            self._on_error(self.last_error)
            log.info("%s: recovered from %s", self.name, type(self.last_error).__name__)
            self.last_error = None
            self._state = LifecycleState.UNCONFIGURED
        return self

    def cleanup(self) -> "Device":
        """Disconnect; the device can be configured again."""
        self._transition((LifecycleState.INACTIVE,), LifecycleState.UNCONFIGURED, self._on_cleanup, "clean up")
        return self

    def shutdown(self) -> None:
        """Stop, disconnect and finalize from any state. Safe to call twice."""
        with self._transition_lock:
            if self._state is LifecycleState.FINALIZED:
                return
            try:
                if self._state is LifecycleState.ERROR:
                    self._on_error(self.last_error)
                if self._state is LifecycleState.ACTIVE:
                    self._on_deactivate()
                if self._state in (LifecycleState.ACTIVE, LifecycleState.INACTIVE):
                    self._on_cleanup()
            finally:
                self._state = LifecycleState.FINALIZED
                self._on_shutdown()

    def __enter__(self) -> "Device":
        self.configure()
        self.activate()
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    # -- driver callbacks (override what you need) -----------------------
    def _on_configure(self) -> None:
        """Open connections; raise DeviceNotConnectedError if unreachable."""

    def _on_activate(self) -> None:
        """Enable motors / subscriptions."""

    def _on_deactivate(self) -> None:
        """Stop motion. Default: call the interface's stop if it has one."""
        stop = getattr(self, "_do_stop", None)
        if stop is not None:
            stop()

    def _on_cleanup(self) -> None:
        """Close connections."""

    def _on_shutdown(self) -> None:
        """Release anything left after finalization."""

    def _on_error(self, error: Optional[BaseException]) -> None:
        """Bring the hardware to a safe, disconnected state after a failed
        transition. Default: stop motion if possible, then ``_on_cleanup``."""
        stop = getattr(self, "_do_stop", None)
        if stop is not None:
            try:
                stop()
            except Exception:  # the link may be what failed; cleanup still runs
                log.debug("%s: stop during error recovery failed", self.name, exc_info=True)
        self._on_cleanup()

    def _halt(self, do_stop: Callable[[], None]) -> None:
        """What every interface's ``stop()`` does: reach the driver whenever
        something may be connected; in the error state a failing stop is logged,
        not raised (the caller wants motion to end, not a second error)."""
        if self._state in (LifecycleState.ACTIVE, LifecycleState.INACTIVE):
            do_stop()
        elif self._state is LifecycleState.ERROR:
            try:
                do_stop()
            except Exception:
                log.warning("%s: stop in the error state failed", self.name, exc_info=True)

    # -- description -----------------------------------------------------
    @property
    def observation_features(self) -> dict[str, Any]:
        """What this device reports; answers in every state, even disconnected."""
        return {}

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} {self._state.value}>"


def _require(device: Device, allowed: tuple[LifecycleState, ...], what: str) -> None:
    if device.state not in allowed:
        if device.state is LifecycleState.UNCONFIGURED:
            raise DeviceNotConnectedError(f"{device.name}: {what} needs a configured device; call configure() first")
        if device.state is LifecycleState.FINALIZED:
            raise DeviceStateError(f"{device.name}: {what} on a finalized device; create a new one")
        if device.state is LifecycleState.ERROR:
            raise DeviceStateError(f"{device.name}: {what} refused, the device is in the error state "
                                   f"({device.last_error}); call recover(), then configure() and activate()")
        raise DeviceStateError(f"{device.name}: {what} needs state active, device is {device.state.value}; call activate()")


def command(fn: F) -> F:
    """Guard: only in the active state."""

    @functools.wraps(fn)
    def wrapper(self: Device, *args: Any, **kwargs: Any) -> Any:
        _require(self, (LifecycleState.ACTIVE,), f"{fn.__name__}()")
        check_may_act(f"{self.name}: {fn.__name__}()")  # a thread left behind by a reported call
        return fn(self, *args, **kwargs)

    return wrapper  # type: ignore[return-value]


def readable(fn: F) -> F:
    """Guard: inactive or active (connected)."""

    @functools.wraps(fn)
    def wrapper(self: Device, *args: Any, **kwargs: Any) -> Any:
        _require(self, (LifecycleState.INACTIVE, LifecycleState.ACTIVE), f"{fn.__name__}()")
        return fn(self, *args, **kwargs)

    return wrapper  # type: ignore[return-value]
