"""``omniact report RUN_DIR``: one self-contained HTML page per run."""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Union

from .html import render_html
from .run_folder import ReportError, RunFolder, read_run_folder

__all__ = ["ReportError", "RunFolder", "read_run_folder", "render_html", "write_report"]


def write_report(run_dir: Union[str, Path], out: Optional[Union[str, Path]] = None) -> Path:
    """Render ``run_dir`` to ``out`` (default ``RUN_DIR/report.html``); returns the path written."""
    run = read_run_folder(run_dir)
    target = Path(out) if out is not None else run.path / "report.html"
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(render_html(run), encoding="utf-8")
    tmp.replace(target)
    return target
