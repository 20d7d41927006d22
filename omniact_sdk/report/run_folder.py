"""Read a run folder (``run.json``, ``steps.jsonl``, ``frames/``) as written by
:class:`omniact_sdk.trace.RunTrace`; tolerant of runs that crashed mid-way."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

from ..errors import OmniActError
from ..trace import read_steps

__all__ = ["ReportError", "RunFolder", "read_run_folder"]


class ReportError(OmniActError, ValueError):
    """The folder is not a run folder, or its files cannot be read."""


@dataclass
class RunFolder:
    path: Path
    meta: dict[str, Any]
    steps: list[dict[str, Any]] = field(default_factory=list)

    @property
    def request(self) -> str:
        return str(self.meta.get("request") or "")

    @property
    def score(self) -> Optional[dict[str, Any]]:
        s = self.meta.get("score")
        return s if isinstance(s, dict) else None

    def frame_path(self, ref: str) -> Optional[Path]:
        """The file a frame reference names, only if it lies inside the run folder."""
        try:
            p = (self.path / ref).resolve()
            root = self.path.resolve()
        except (OSError, ValueError):
            return None
        if root not in p.parents or not p.is_file():
            return None
        return p


def read_run_folder(path: Union[str, Path]) -> RunFolder:
    p = Path(path)
    meta_file = p / "run.json"
    if not meta_file.is_file():
        what = "does not exist" if not p.exists() else "has no run.json"
        raise ReportError(f"{p} {what}; pass a run folder written by 'omniact run' (it holds run.json and steps.jsonl)")
    try:
        meta = json.loads(meta_file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ReportError(f"{meta_file}: cannot read it as JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise ReportError(f"{meta_file}: expected a JSON object, got {type(meta).__name__}")
    steps = [s for s in read_steps(p) if isinstance(s, dict)]
    return RunFolder(path=p, meta=meta, steps=steps)
