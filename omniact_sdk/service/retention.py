"""Run-folder retention: a long-running service writes a folder per request,
so it keeps the newest ``keep`` and none older than ``max_age_s``."""

from __future__ import annotations

import logging
import shutil
import time
from pathlib import Path
from typing import Collection, Optional

__all__ = ["prune_runs"]

log = logging.getLogger("omniact.service.retention")


def prune_runs(root: Path, *, keep: int, max_age_s: float, protect: Collection[str] = (),
               now: Optional[float] = None) -> list[Path]:
    """Delete run folders under ``root`` (those holding ``run.json``) beyond the
    newest ``keep`` or older than ``max_age_s``; ``protect`` names folders in use.
    Returns what was deleted. Folders without ``run.json`` are not run folders: left alone."""
    if keep < 1:
        raise ValueError("keep must be at least 1")
    root = Path(root)
    if not root.is_dir():
        return []
    now = time.time() if now is None else now
    runs = []
    for child in root.iterdir():
        meta = child / "run.json"
        if child.is_dir() and not child.is_symlink() and meta.is_file():
            runs.append((meta.stat().st_mtime, child))
    runs.sort(reverse=True)
    protected = {str(Path(p).resolve()) for p in protect}
    deleted = []
    for index, (mtime, path) in enumerate(runs):
        if index < keep and now - mtime <= max_age_s:
            continue
        if str(path.resolve()) in protected:
            continue
        try:
            shutil.rmtree(path)
            deleted.append(path)
        except OSError as exc:
            log.warning("run folder %s could not be deleted: %s", path, exc)
    return deleted
