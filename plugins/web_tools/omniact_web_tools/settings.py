"""The ``[settings.web_tools]`` table: defaults for every tool, plus one
sub-table per tool that picks its provider and service::

    [settings.web_tools]
    provider = "offline"            # every tool's default: "offline" or "http"
    timeout_s = 10

    [settings.web_tools.web_search]
    provider = "searxng"            # or "http": the tool's real service
    base_url = "http://127.0.0.1:8888"
    api_key_env = "SEARXNG_TOKEN"   # name of an environment variable, never the key itself

Secrets come from ``api_key_env`` (preferred) or ``api_key`` in the deployment
file; both are kept out of logs, results and ``repr``.
"""

from __future__ import annotations

import os
from datetime import datetime
from typing import Annotated, Any, Mapping, Optional, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, SecretStr

from omniact_sdk.config import section
from omniact_sdk.errors import ConfigError

from . import TOOL_NAMES
from .safe_http import HttpPolicy, Origin

__all__ = ["GeneralSettings", "ToolSettings", "UrlStr", "load_settings", "policy_for"]

T = TypeVar("T", bound="ToolSettings")


def _check_url(value: str) -> str:
    Origin.of(value)  # raises ValueError with a readable message
    return value.rstrip("/")


#: An http(s) URL with a host; trailing slashes are dropped.
UrlStr = Annotated[str, AfterValidator(_check_url)]


class _Closed(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _Limits(_Closed):
    timeout_s: Optional[float] = Field(default=None, gt=0, le=300, description="read budget per request")
    connect_timeout_s: Optional[float] = Field(default=None, gt=0, le=60)
    max_bytes: Optional[int] = Field(default=None, ge=256, le=50_000_000, description="response size cap")
    retries: Optional[int] = Field(default=None, ge=0, le=5, description="extra attempts for GET requests")
    backoff_s: Optional[float] = Field(default=None, ge=0, le=30)
    allow_private: Optional[bool] = Field(
        default=None, description="allow configured host names that resolve to private addresses")
    user_agent: Optional[str] = Field(default=None, min_length=1, max_length=200)


class GeneralSettings(_Limits):
    """Keys directly under ``[settings.web_tools]``."""

    provider: str = Field(default="offline", description="default provider of every tool: offline | http")
    timeout_s: Optional[float] = Field(default=10.0, gt=0, le=300)
    connect_timeout_s: Optional[float] = Field(default=3.0, gt=0, le=60)
    max_bytes: Optional[int] = Field(default=1_000_000, ge=256, le=50_000_000)
    retries: Optional[int] = Field(default=2, ge=0, le=5)
    backoff_s: Optional[float] = Field(default=0.5, ge=0, le=30)
    allow_private: Optional[bool] = False
    user_agent: Optional[str] = "omniact-web-tools/0.1 (OmniAct SDK)"
    call_timeout_s: float = Field(default=30.0, gt=0, le=600, description="whole-call budget, retries included")
    data_dir: Optional[str] = Field(default=None, description="folder whose JSON files replace the shipped offline data")
    timezone: Optional[str] = Field(default=None, description="IANA zone for 'today'; default: the system's")
    fixed_now: Optional[datetime] = Field(
        default=None, description="freeze the clock of offline providers and current_time (demos, tests)")


class ToolSettings(_Limits):
    """One ``[settings.web_tools.<tool>]`` table. Tools subclass it for their own keys."""

    provider: Optional[str] = Field(default=None, description="offline, http, or the service name")
    base_url: Optional[UrlStr] = None
    api_key_env: Optional[str] = Field(default=None, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")
    api_key: Optional[SecretStr] = Field(default=None, description="prefer api_key_env: files get copied around")

    def endpoints(self) -> list[str]:
        """Every configured URL: the only origins this tool may contact."""
        return [v for k, v in self if k.endswith("_url") and isinstance(v, str)]

    def secret(self, tool: str) -> Optional[str]:
        if self.api_key_env:
            value = os.environ.get(self.api_key_env)
            if not value:
                raise ConfigError(f"settings.web_tools.{tool}.api_key_env: the environment variable "
                                  f"{self.api_key_env} is not set; export it or remove the setting")
            return value
        return self.api_key.get_secret_value() if self.api_key is not None else None


def load_settings(settings: Mapping[str, Any], tool: str, model: type[T]) -> tuple[GeneralSettings, T]:
    """Validate the general keys and ``tool``'s own table; ConfigError names the key."""
    table = dict(settings.get("web_tools") or {})
    tables = {k: v for k, v in table.items() if isinstance(v, dict)}
    for key in tables:
        if key not in TOOL_NAMES:
            raise ConfigError(f"settings.web_tools.{key}: not a web tool (known: {', '.join(TOOL_NAMES)})")
    general = section({"web_tools": {k: v for k, v in table.items() if k not in tables}}, "web_tools",
                      GeneralSettings)
    own_key = f"web_tools.{tool}"
    own = section({own_key: tables.get(tool, {})}, own_key, model)
    return general, own


def policy_for(general: GeneralSettings, own: ToolSettings) -> HttpPolicy:
    """Tool values override the general ones."""

    def pick(name: str) -> Any:
        value = getattr(own, name)
        return getattr(general, name) if value is None else value

    return HttpPolicy(
        connect_timeout_s=pick("connect_timeout_s"),
        timeout_s=pick("timeout_s"),
        max_bytes=pick("max_bytes"),
        retries=pick("retries"),
        backoff_s=pick("backoff_s"),
        allow_private=pick("allow_private"),
        user_agent=pick("user_agent"),
    )
