"""The one exception providers raise; the skill base turns it into a SkillResult."""

from __future__ import annotations

from typing import Any

from omniact_sdk.actions import ResultCode


class ToolError(Exception):
    """An expected failure of a tool call.

    ``reason`` is a stable machine-readable word (``timeout``, ``http_status``,
    ``too_large``, ``bad_body``, ``schema_mismatch``, ``redirect_refused``,
    ``private_address``, ``not_found``, ``config``, ...) put in the result's data.
    """

    def __init__(self, code: ResultCode, message: str, *, reason: str, **data: Any) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
        self.reason = reason
        self.data = data
