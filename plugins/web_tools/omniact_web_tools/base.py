"""The base class of the twelve tools: provider choice, settings, and turning
every expected failure into a :class:`SkillResult` with a clear code.

A tool subclass sets ``name``, ``Params``, ``Result``, ``Settings``,
``service`` (the name of its real provider, e.g. ``searxng``) and implements
``offline(params, env)``, ``online(params, env)`` and ``result_message(result)``.
"""

from __future__ import annotations

import time
from functools import lru_cache
from dataclasses import dataclass
from datetime import datetime, tzinfo
from typing import Any, Callable, ClassVar, Optional, TypeVar
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

from pydantic import BaseModel, ConfigDict, TypeAdapter, ValidationError

from omniact_sdk.actions import ActionType, Domain, ResultCode, SkillResult
from omniact_sdk.errors import ConfigError, SkillCancelled, SkillFailure
from omniact_sdk.skills import Skill, SkillContext

from .offline import load_data
from .safe_http import SafeHttpClient
from .settings import GeneralSettings, ToolSettings, load_settings, policy_for

__all__ = ["ResultModel", "ToolEnv", "WebTool", "parse_wire"]

T = TypeVar("T")


class ResultModel(BaseModel):
    """Base of the tools' result models: closed, so a provider cannot leak extra keys."""

    model_config = ConfigDict(extra="forbid")


class WireModel(BaseModel):
    """Base of models that check a service's response; unknown keys are ignored."""

    model_config = ConfigDict(extra="ignore")


@lru_cache(maxsize=128)
def _adapter(shape: Any) -> TypeAdapter[Any]:
    return TypeAdapter(shape)


def parse_wire(shape: Any, data: Any, source: str) -> Any:
    """Validate a service response against a model or type (``list[Model]``);
    a mismatch is a FAILED result naming the first bad field."""
    try:
        return _adapter(shape).validate_python(data)
    except ValidationError as exc:
        first = exc.errors(include_url=False)[0]
        where = ".".join(str(p) for p in first.get("loc", ())) or "(top level)"
        raise SkillFailure(ResultCode.FAILED, f"{source} answered in an unexpected shape: {where}: {first.get('msg')}",
                        reason="schema_mismatch") from None


@dataclass
class ToolEnv:
    """What a provider gets: validated settings, the HTTP client, clock and data."""

    tool: str
    provider: str
    general: GeneralSettings
    settings: ToolSettings
    ctx: SkillContext
    started: float

    def url(self, field: str = "base_url") -> str:
        value = getattr(self.settings, field, None)
        if not value:
            raise SkillFailure(ResultCode.UNAVAILABLE,
                            f"settings.web_tools.{self.tool}.{field} is not set; set it to your "
                            f"{self.provider} server or use provider = \"offline\"", reason="config")
        return value

    def http(self) -> SafeHttpClient:
        deadline = self.started + self.general.call_timeout_s
        if self.ctx.deadline is not None:
            deadline = min(deadline, self.ctx.deadline)
        return SafeHttpClient(policy_for(self.general, self.settings), self.settings.endpoints(),
                              cancel=self.ctx.cancel, deadline=deadline)

    def api_key(self) -> Optional[str]:
        return self.settings.secret(self.tool)

    def tz(self) -> tzinfo:
        """The deployment's time zone (``timezone`` setting, else the system's)."""
        if self.general.timezone:
            try:
                return ZoneInfo(self.general.timezone)
            except (ZoneInfoNotFoundError, ValueError):
                raise SkillFailure(ResultCode.UNAVAILABLE, f"settings.web_tools.timezone: unknown time zone "
                                f"{self.general.timezone!r} (use an IANA name such as Europe/Berlin)",
                                reason="config") from None
        return datetime.now().astimezone().tzinfo  # type: ignore[return-value]

    def now(self) -> datetime:
        """Aware current time: the frozen ``fixed_now`` if configured, else the system clock."""
        fixed = self.general.fixed_now
        if fixed is not None:
            return fixed if fixed.tzinfo is not None else fixed.replace(tzinfo=self.tz())
        return datetime.now(self.tz())

    def data(self, name: str) -> Any:
        return load_data(name, self.general.data_dir)

    def resource(self, key: str, factory: Callable[[], T]) -> T:
        return self.ctx.resource(f"web_tools.{self.tool}.{key}", factory)


class WebTool(Skill):
    """One web/API tool with an offline and a real provider."""

    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Result: ClassVar[type[BaseModel]]
    Settings: ClassVar[type[ToolSettings]] = ToolSettings
    service: ClassVar[str]  # the real provider's name
    offline_name: ClassVar[str] = "offline"

    def offline(self, params: Any, env: ToolEnv) -> BaseModel:
        raise NotImplementedError

    def online(self, params: Any, env: ToolEnv) -> BaseModel:
        raise NotImplementedError

    def result_message(self, result: Any) -> str:
        """What a person would say about the result: one or two sentences, whole
        titles, no field names (it is also the result's ``answer``)."""
        return "ok"

    def providers(self) -> dict[str, Callable[[Any, ToolEnv], BaseModel]]:
        return {self.offline_name: self.offline, self.service: self.online}

    def _provider(self, general: GeneralSettings, own: ToolSettings) -> str:
        chosen = own.provider or general.provider
        names = self.providers()
        if chosen == "http":
            chosen = self.service
        elif chosen == "offline":
            chosen = self.offline_name
        if chosen not in names:
            raise ConfigError(f"settings.web_tools.{self.name}.provider: unknown provider {chosen!r} "
                              f"(choose offline, http or {', '.join(sorted(names))})")
        return chosen

    def execute(self, params: Any, ctx: SkillContext) -> SkillResult:
        provider = "?"
        try:
            general, own = load_settings(ctx.settings, self.name, self.Settings)
            provider = self._provider(general, own)
            env = ToolEnv(self.name, provider, general, own, ctx, time.monotonic())
            result = self.providers()[provider](params, env)
            result = self.Result.model_validate(result)
            message = self.result_message(result)
            data = {"provider": provider, **result.model_dump(mode="json")}
            data.setdefault("answer", message)  # what a spoken report says (see spoken.py)
            return SkillResult(code=ResultCode.OK, message=message, data=data)
        except SkillFailure as exc:
            return SkillResult(code=exc.code, message=f"{self.name}: {exc.message}",
                               data={"provider": provider, **exc.data})
        except ConfigError as exc:
            return SkillResult(code=ResultCode.UNAVAILABLE, message=f"{self.name} is misconfigured: {exc}",
                               data={"provider": provider, "reason": "config"})
        except SkillCancelled as exc:
            return SkillResult(code=ResultCode.CANCELLED, message=f"{self.name} cancelled: {exc}",
                               data={"provider": provider, "reason": "cancelled"})
        except Exception as exc:  # a bug, not an expected failure: report it, never crash the executor
            ctx.logger.exception("web tool %s failed unexpectedly", self.name)
            return SkillResult(code=ResultCode.ERROR, message=f"{self.name}: unexpected {type(exc).__name__}: {exc}",
                               data={"provider": provider, "reason": "bug"})
