"""Which skill call the current thread acts for.

The executor binds a :class:`CallScope` around every call it runs. Once it has
reported a code for that call without the skill having returned (a time limit,
an emergency stop), the scope is closed, and every SDK primitive that acts (a
HAL device command, an HTTP request of a web tool, an output channel) calls
:func:`check_may_act` first and refuses with :class:`CallAlreadyReported`. So a
call reported with a code never acts afterwards, even if its skill ignores its
cancel token. Plugin code that acts by its own means should call
``check_may_act`` (or ``SkillContext.check_may_act``) before each action.

A scope is a context variable: threads a skill starts itself do not inherit it
(copy the context with ``contextvars.copy_context().run`` to keep the guard).
"""

from __future__ import annotations

import contextvars
import threading
from typing import Iterator, Optional
from contextlib import contextmanager

from .errors import CallAlreadyReported

__all__ = ["CallScope", "bound_scope", "check_may_act", "current_scope"]


class CallScope:
    """One call's right to act: open until :meth:`close` is called with the code reported."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._lock = threading.Lock()
        self.reported: Optional[str] = None

    def close(self, code: str) -> None:
        with self._lock:
            if self.reported is None:
                self.reported = code

    def check(self, what: str) -> None:
        if self.reported is not None:
            raise CallAlreadyReported(f"{what} refused: the call of {self.name} was already reported "
                                      f"{self.reported}; a reported call never acts afterwards")


_current: contextvars.ContextVar[Optional[CallScope]] = contextvars.ContextVar("omniact_call_scope", default=None)


def current_scope() -> Optional[CallScope]:
    return _current.get()


@contextmanager
def bound_scope(scope: CallScope) -> Iterator[CallScope]:
    reset = _current.set(scope)
    try:
        yield scope
    finally:
        _current.reset(reset)


def check_may_act(what: str) -> None:
    """Raise :class:`CallAlreadyReported` if the current call was already reported (no-op outside a call)."""
    scope = _current.get()
    if scope is not None:
        scope.check(what)
