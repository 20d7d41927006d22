"""What the device skills share: getting the hub, picking the device,
time budgets and the shape of the result ``data``."""

from __future__ import annotations

import time
from typing import Any, Callable, ClassVar, Optional

from omniact_sdk.actions import ResultCode, SkillResult
from omniact_sdk.errors import ConfigError, SkillFailure
from omniact_sdk.skills import Skill, SkillContext

from ..commands import CommandError, encode
from ..devices import DeviceSpec, normalize_name
from ..directory import AmbiguousDevice, DeviceConflict, UnknownDevice
from ..hub import CommandOutcome, MqttHub


SETTLE_WAIT = 0.5  # seconds a call for an unknown name waits for late announcements after a connect


class MqttSkill(Skill):
    """Base of the device skills: ``run`` does the device-specific part."""

    kind: ClassVar[str]

    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        try:
            hub = MqttHub.from_context(ctx)
        except ConfigError as exc:
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"{exc} (fix [settings.mqtt] in the deployment file)")
        s = hub.settings
        err = hub.ready(_budget(s.connect_timeout, ctx))
        if err:
            return SkillResult.failure(ResultCode.UNAVAILABLE, err, broker=hub.url)
        try:
            try:
                return self.run(params, ctx, hub, _budget(s.command_timeout, ctx))
            except UnknownDevice:
                # Right after connecting, some brokers (amqtt) still trickle retained announcements,
                # and devices answer the birth message with theirs: retry as devices arrive.
                if not hub.settling():
                    raise
                return self._retry_while_settling(params, ctx, hub)
        except SkillFailure as exc:
            return exc.to_result()
        except UnknownDevice as exc:
            return SkillResult.failure(ResultCode.NOT_FOUND, str(exc), device=exc.name, known=exc.known)
        except DeviceConflict as exc:
            return SkillResult.failure(ResultCode.INVALID, str(exc), device=exc.name, candidates=exc.candidates,
                                       conflict=exc.sources)
        except CommandError as exc:
            return SkillResult.failure(ResultCode.REJECTED, str(exc))
        except AmbiguousDevice as exc:
            return SkillResult.failure(ResultCode.INVALID, str(exc), device=exc.name, candidates=exc.candidates)

    def run(self, params: Any, ctx: SkillContext, hub: MqttHub, timeout: float) -> SkillResult:
        raise NotImplementedError

    def _retry_while_settling(self, params: Any, ctx: SkillContext, hub: MqttHub) -> SkillResult:
        deadline = time.monotonic() + _budget(SETTLE_WAIT, ctx)
        while True:
            known = len(hub.devices())
            hub.directory.wait(lambda: len(hub.devices()) != known, deadline - time.monotonic())
            try:
                return self.run(params, ctx, hub, _budget(hub.settings.command_timeout, ctx))
            except UnknownDevice:
                if time.monotonic() >= deadline:
                    raise


def _budget(seconds: float, ctx: SkillContext) -> float:
    remaining = ctx.remaining()
    return seconds if remaining is None else max(0.0, min(seconds, remaining))


def pick_device(hub: MqttHub, kind: str, name: str, default: Optional[str], generic: tuple[str, ...]) -> DeviceSpec:
    """The device a call means: its name, else the configured default, else the
    only device of that kind."""
    wanted = normalize_name(name or "")
    if wanted and wanted not in generic:
        return hub.directory.resolve(kind, name)
    if default:
        return hub.directory.resolve(kind, default)
    devices = hub.devices(kind)
    if len(devices) == 1:
        return devices[0]
    if not devices:
        raise UnknownDevice(kind, name or "(any)", [])
    raise AmbiguousDevice(name or "(unnamed)", [d.name for d in devices])


def verified(
    hub: MqttHub,
    spec: DeviceSpec,
    publishes: list[tuple[str, Any]],
    matches: Callable[[dict[str, Any]], bool],
    requested: dict[str, Any],
    view: Callable[[dict[str, Any]], dict[str, Any]],
    ctx: SkillContext,
    timeout: float,
) -> SkillResult:
    """Send, wait for the echo, and report requested vs observed state."""
    outcome: CommandOutcome = hub.execute(spec, publishes, matches, timeout=timeout, cancel=ctx.cancel)
    data = {
        "device": spec.name,
        "kind": spec.kind,
        "protocol": spec.protocol,
        "requested": requested,
        "observed": view(outcome.observed) if outcome.observed else {},
        "elapsed_ms": round(outcome.elapsed_s * 1000, 2),
    }
    return SkillResult(code=outcome.code, message=outcome.message, data=data)


def send_verified(
    hub: MqttHub,
    spec: DeviceSpec,
    want: dict[str, Any],
    matches: Callable[[dict[str, Any]], bool],
    requested: dict[str, Any],
    view: Callable[[dict[str, Any]], dict[str, Any]],
    ctx: SkillContext,
    timeout: float,
) -> SkillResult:
    """:func:`verified` for a wanted state, encoded for the device's protocol."""
    return verified(hub, spec, encode(spec, want), matches, requested, view, ctx, timeout)
