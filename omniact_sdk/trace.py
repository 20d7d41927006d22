"""Run folders: what the agent did, step by step, for people and for tools.

    RUN_DIR/run.json      request, times, outcome, final report, config, score
    RUN_DIR/steps.jsonl   one JSON object per step (planner step, outcomes, verdicts, frame paths)
    RUN_DIR/frames/*.png  the frames the monitor saw (before / during / after)

``omniact report RUN_DIR`` turns a run folder into one HTML page.
"""

from __future__ import annotations

import json
import os
import re
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Optional, Union

if TYPE_CHECKING:
    from .actions import PlannerStep, StepFeedback

__all__ = ["RunTrace", "default_runs_dir", "new_run_dir", "read_steps"]


def default_runs_dir() -> Path:
    """``$OMNIACT_RUNS_DIR``, else ``$XDG_DATA_HOME/omniact/runs`` (``~/.local/share/omniact/runs``)."""
    env = os.environ.get("OMNIACT_RUNS_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "omniact" / "runs"


def _slug(text: str, limit: int = 40) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return slug[:limit].rstrip("-") or "run"


def new_run_dir(request: str, root: Optional[Path] = None) -> Path:
    """A fresh, never-reused folder named by time and request."""
    root = Path(root) if root is not None else default_runs_dir()
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    base = root / f"{stamp}-{_slug(request)}"
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    (path / "frames").mkdir(parents=True)
    return path


def _iso(ts: float) -> str:
    return datetime.fromtimestamp(ts, tz=timezone.utc).isoformat(timespec="milliseconds")


class RunTrace:
    """Writes one run folder. Each step is appended and flushed as it ends, so a
    run that crashes still leaves a readable trace."""

    def __init__(self, run_dir: Path, request: str, *, config: Optional[dict[str, Any]] = None,
                 task_id: Optional[str] = None, on_step: Optional[Callable[[dict[str, Any]], None]] = None) -> None:
        self.dir = Path(run_dir)
        self.on_step = on_step  # a live view (omniact serve's event stream) of each record as written
        (self.dir / "frames").mkdir(parents=True, exist_ok=True)
        self.started = time.time()
        self.meta: dict[str, Any] = {
            "request": request, "started": _iso(self.started), "finished": None, "outcome": "running",
            "final_report": None, "steps": 0, "config": config or {}, "task_id": task_id, "score": None,
        }
        self._steps = open(self.dir / "steps.jsonl", "a", encoding="utf-8")
        self._write_meta()

    def _write_meta(self) -> None:
        tmp = self.dir / "run.json.tmp"
        tmp.write_text(json.dumps(self.meta, indent=2, default=str) + "\n", encoding="utf-8")
        tmp.replace(self.dir / "run.json")  # atomic: a reader never sees half a file

    def save_frame(self, image: Any, name: str) -> str:
        """Write an RGB array as PNG under frames/; returns the path relative to the run folder."""
        from .models.images import encode_png

        safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
        rel = f"frames/{safe}.png"
        (self.dir / rel).write_bytes(encode_png(image))
        return rel

    def step(self, *, step_number: int, t_start: float, memory_tokens: int,
             planner_step: Optional["PlannerStep"], feedback: Optional["StepFeedback"],
             validation_error: Optional[str] = None, extra: Optional[dict[str, Any]] = None) -> None:
        record: dict[str, Any] = {
            "step_number": step_number,
            "t_start": t_start,
            "t_end": time.time(),
            "memory_tokens": memory_tokens,
            "planner_step": planner_step.model_dump(mode="json") if planner_step is not None else None,
            "validation_error": validation_error,
            "outcomes": [self._relative_frames(o.model_dump(mode="json")) for o in feedback.outcomes]
            if feedback is not None else [],
        }
        if extra:
            record.update(extra)
        self._steps.write(json.dumps(record, default=str) + "\n")
        self._steps.flush()
        self.meta["steps"] = step_number
        self._write_meta()
        if self.on_step is not None:
            self.on_step(record)

    def _relative_frames(self, outcome: dict[str, Any]) -> dict[str, Any]:
        # Frames the executor wrote into this run folder are referenced relative to it,
        # so the folder can be moved or archived.
        root = self.dir.resolve()
        refs = []
        for ref in outcome.get("frames") or []:
            try:
                refs.append(Path(ref).resolve().relative_to(root).as_posix())
            except (ValueError, OSError):
                refs.append(ref)
        outcome["frames"] = refs
        return outcome

    def finish(self, outcome: str, final_report: Optional[str], *, score: Optional[dict[str, Any]] = None) -> None:
        self.meta.update(finished=_iso(time.time()), outcome=outcome, final_report=final_report)
        if score is not None:
            self.meta["score"] = score
        self._write_meta()
        self._steps.close()


def read_steps(run_dir: Union[str, Path]) -> list[dict[str, Any]]:
    """The records of ``RUN_DIR/steps.jsonl`` (a missing file: no steps; a torn
    last line from a crash is skipped)."""
    path = Path(run_dir) / "steps.jsonl"
    if not path.is_file():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out
