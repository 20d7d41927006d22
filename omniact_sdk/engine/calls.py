"""Where skill code runs: its own daemon thread per call, or a child process.

Rules (docs/reliability.md):

- Every call gets a fresh daemon thread, so a call never waits in a queue
  behind hung ones and starts late, and a hung skill cannot keep the process
  alive after the run ended.
- The threads are bounded per skill, not shared: at most ``per_skill`` calls of
  one skill may be unfinished (running, or left behind after their result was
  reported); a further call of that skill is refused UNAVAILABLE without being
  started, and the other skills are not affected.
- A skill with ``isolation = "process"`` (or named in the executor's
  ``isolate`` list) runs in a forked child process that is killed at its time
  limit: a call that cannot be cancelled still never acts afterwards.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextvars
import logging
import multiprocessing
import threading
import time
from collections import Counter
from typing import TYPE_CHECKING, Callable, Optional

from ..actions import ResultCode, SkillResult

if TYPE_CHECKING:
    from ..skills import SkillContext
    from ..validation import BoundCall

__all__ = ["CallThreads", "run_in_process"]

log = logging.getLogger("omniact.engine")


class CallThreads:
    """Starts one daemon thread per call, at most ``per_skill`` unfinished per skill."""

    def __init__(self, per_skill: int) -> None:
        if per_skill < 1:
            raise ValueError("per_skill must be >= 1")
        self.per_skill = per_skill
        self._lock = threading.Lock()
        self._unfinished: Counter[str] = Counter()

    def unfinished(self, skill: Optional[str] = None) -> int:
        with self._lock:
            return sum(self._unfinished.values()) if skill is None else self._unfinished[skill]

    def start(self, skill: str, fn: Callable[[], SkillResult]) -> Optional["cf.Future[SkillResult]"]:
        """Run ``fn`` in a new thread; None (nothing started) when ``skill`` has no thread left."""
        with self._lock:
            if self._unfinished[skill] >= self.per_skill:
                return None
            self._unfinished[skill] += 1
        fut: "cf.Future[SkillResult]" = cf.Future()
        fut.set_running_or_notify_cancel()
        context = contextvars.copy_context()

        def body() -> None:
            try:
                fut.set_result(context.run(fn))
            except BaseException as exc:  # _execute turns skill errors into results; this is a bug
                fut.set_exception(exc)
            finally:
                with self._lock:
                    self._unfinished[skill] -= 1

        threading.Thread(target=body, name=f"omniact-skill-{skill}", daemon=True).start()
        return fut

    def refusal(self, skill: str) -> SkillResult:
        return SkillResult.failure(
            ResultCode.UNAVAILABLE,
            f"{skill} was not started: {self.per_skill} earlier calls of it have not finished (they ran past "
            "their time limit and were reported); raise [settings.executor] max_workers, or fix the skill",
            unfinished=self.per_skill)


def run_in_process(bound: "BoundCall", ctx: "SkillContext", timeout: float,
                   execute: Callable[["BoundCall", "SkillContext"], SkillResult],
                   stop: Optional[threading.Event] = None) -> SkillResult:
    """Run ``execute(bound, ctx)`` in a forked child process; killed at ``timeout``
    (or when ``stop`` is set). The child gets no shared resources and no devices:
    its copies of them would share the parent's sockets."""
    from ..skills import SkillContext

    child_ctx = SkillContext(settings=ctx.settings, cancel=ctx.cancel, deadline=ctx.deadline)
    mp = multiprocessing.get_context("fork")  # fork: the skill object need not be picklable
    receiver, sender = mp.Pipe(duplex=False)

    def child() -> None:
        result = execute(bound, child_ctx)
        sender.send(result.model_dump(mode="json"))

    proc = mp.Process(target=child, name=f"omniact-isolated-{bound.name}", daemon=True)
    proc.start()
    sender.close()
    deadline = time.monotonic() + timeout
    try:
        while True:
            left = deadline - time.monotonic()
            if receiver.poll(min(max(left, 0.0), 0.05)):
                try:
                    return SkillResult.model_validate(receiver.recv())
                except (EOFError, OSError, ValueError) as exc:
                    return SkillResult.failure(ResultCode.ERROR, f"{bound.name} (isolated) sent no result: {exc}")
            if not proc.is_alive() and not receiver.poll(0):
                return SkillResult.failure(ResultCode.ERROR, f"{bound.name} (isolated) exited with code "
                                                             f"{proc.exitcode} and sent no result")
            if stop is not None and stop.is_set():
                return SkillResult.failure(ResultCode.CANCELLED, f"{bound.name} was stopped (emergency stop); "
                                                                 "its process was killed", emergency_stop=True)
            if left <= 0:
                return SkillResult.failure(ResultCode.TIMEOUT, f"{bound.name} did not finish within {timeout:g} s; "
                                                               "its process was killed", isolated=True)
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)
        receiver.close()
