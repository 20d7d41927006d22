"""Errors of model clients. Each says what failed and what to try."""

from __future__ import annotations

from ..errors import OmniActError


class ModelError(OmniActError):
    """The model endpoint answered with an error or something unusable."""

    def __init__(self, message: str, *, status: int | None = None, body: str = "") -> None:
        super().__init__(message)
        self.status = status
        self.body = body


class ModelTimeoutError(ModelError, TimeoutError):
    """No answer within the client's timeout (after every retry)."""


class ModelUnavailableError(ModelError, ConnectionError):
    """The endpoint could not be reached or kept failing with transient errors."""
