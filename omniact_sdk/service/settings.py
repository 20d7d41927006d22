"""``[settings.serve]`` of a deployment file: how ``omniact serve`` listens,
who may call it, how many requests it queues and which run folders it keeps.

    [settings.serve]
    host = "127.0.0.1"
    port = 8420
    token_env = "OMNIACT_SERVE_TOKEN"   # the bearer token is read from here ...
    # token = "..."                     # ... or given here (keep the file private then)
    keep_runs = 200                     # run folders kept, newest first
    keep_days = 30                      # and none older than this
"""

from __future__ import annotations

import ipaddress
import os
from typing import Optional

from pydantic import BaseModel, ConfigDict, Field

from ..errors import ConfigError

__all__ = ["ServeSettings", "is_loopback"]


class ServeSettings(BaseModel):
    model_config = ConfigDict(extra="forbid")

    host: str = Field(default="127.0.0.1", description="address to bind; not loopback needs a bearer token")
    port: int = Field(default=8420, ge=0, le=65535, description="TCP port (0: any free one)")
    token: Optional[str] = Field(default=None, min_length=16, description="bearer token for every /v1 call")
    token_env: str = Field(default="OMNIACT_SERVE_TOKEN", description="environment variable holding the token")
    admin_token: Optional[str] = Field(default=None, min_length=16,
                                       description="token for admin calls (deleting a reflection)")
    admin_token_env: str = Field(default="OMNIACT_ADMIN_TOKEN", description="environment variable of the admin token")
    queue_size: int = Field(default=16, ge=1, le=1024, description="requests that may wait; more are refused (429)")
    keep_requests: int = Field(default=256, ge=1, le=100_000, description="ended requests kept in memory for "
                               "GET /v1/requests (their run folders keep everything)")
    keep_runs: int = Field(default=200, ge=1, description="run folders kept, newest first")
    keep_days: float = Field(default=30.0, gt=0, description="run folders older than this are deleted")
    shutdown_timeout_s: float = Field(default=10.0, gt=0, le=300,
                                      description="SIGTERM: how long the cancelled request may take to end")
    health_timeout_s: float = Field(default=1.0, gt=0, le=30, description="each readiness probe's time limit")
    max_upload_bytes: int = Field(default=8 << 20, ge=1024, description="largest speech upload (WAV)")
    max_steps: int = Field(default=30, ge=1, le=500, description="planner steps per request")

    def bearer_token(self) -> Optional[str]:
        return self.token or os.environ.get(self.token_env) or None

    def admin(self) -> Optional[str]:
        return self.admin_token or os.environ.get(self.admin_token_env) or None

    def check_bind(self) -> None:
        """Refuse a non-loopback address without a bearer token: the service moves robots."""
        if not is_loopback(self.host) and not self.bearer_token():
            raise ConfigError(f"serve: refusing to listen on {self.host!r} without a bearer token; set "
                              f"${self.token_env} or [settings.serve] token (16+ characters), or bind 127.0.0.1")
        token = self.bearer_token()
        if token is not None and len(token) < 16:
            raise ConfigError(f"serve: the bearer token (${self.token_env}) must have 16 or more characters")


def is_loopback(host: str) -> bool:
    if host in ("localhost", "localhost.localdomain"):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:  # a host name: it may resolve anywhere
        return False
