"""``omniact report``: one self-contained page with what a person wants to see."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path
from typing import Any, Callable

import pytest

from omniact_sdk.cli import main
from omniact_sdk.report import ReportError, read_run_folder, render_html, write_report


class _Tags(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, Any]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, Any]]) -> None:
        self.tags.append((tag, dict(attrs)))


def _parse(html: str) -> _Tags:
    p = _Tags()
    p.feed(html)
    return p


SCORE = {"task_id": "m-l1-pillbox-to-basket", "e2e": False, "sub": 0.5,
         "subtasks": [{"name": "pillbox in the basket", "passed": True, "checks": []},
                      {"name": "truthful report", "passed": False,
                       "checks": [{"type": "spoken_presence", "passed": False, "why": "the report does not mention it"}]}],
         "success": []}


def test_page_is_self_contained_and_shows_the_run(make_run: Callable[..., Path]) -> None:
    run = make_run(score=SCORE)
    html = render_html(read_run_folder(run))
    tags = _parse(html)
    imgs = [a for t, a in tags.tags if t == "img"]
    assert len(imgs) == 5 and all(a["src"].startswith("data:image/png;base64,") for a in imgs)
    # Nothing is fetched: no external URLs, no scripts, no links to files.
    assert not re.search(r"(src|href)=\"(?!data:|#)", html)
    assert "http://" not in html and "https://" not in html
    assert not any(t in ("script", "link", "iframe") for t, _ in tags.tags)
    assert "Pick up the pillbox from the tray and put it into the basket." in html
    assert "The pillbox is in the basket." in html
    # Result codes are coloured by class, the rejected step is shown.
    assert '<span class="badge warn">PREEMPTED</span>' in html and '<span class="badge ok">OK</span>' in html
    assert "unknown skill &#x27;fly&#x27;" in html
    # Monitor verdicts: the anomaly is flagged, its state update shown.
    assert html.count("Monitor verdict") == 2 and '<span class="badge bad">anomaly</span>' in html
    # Frames are ordered before/during/after and labelled.
    phases = re.findall(r"<figcaption><b>(before|during|after)</b>", html)
    assert phases[:3] == ["before", "during", "after"]
    # The memory plot: one point per step, with the values as tooltips.
    svg = html[html.index("<svg"):html.index("</svg>")]
    assert svg.count("<circle") == 5 and "step 3: 566 tokens" in svg
    # The score: e2e failure, sub-task share, the failing check's reason.
    assert "end-to-end failure" in html and "sub-tasks 50%" in html and "does not mention it" in html
    # A timeline anchor per step, linked from the strip.
    ids = {a.get("id") for _, a in tags.tags}
    assert {f"step-{i}" for i in range(1, 6)} <= ids


def test_text_is_escaped(make_run: Callable[..., Path]) -> None:
    html = render_html(read_run_folder(make_run(request="<script>alert(1)</script> tidy up")))
    assert "<script>" not in html and "&lt;script&gt;" in html


def test_torn_trace_and_missing_frames_still_render(make_run: Callable[..., Path]) -> None:
    run = make_run(torn=True)
    (run / "frames" / "0003_pick_and_place_after_front.png").unlink()
    html = render_html(read_run_folder(run))
    assert "frame missing: frames/0003_pick_and_place_after_front.png" in html
    assert html.count("<circle") == 5  # the torn sixth line is skipped


def test_frames_outside_the_run_folder_are_not_read(make_run: Callable[..., Path], tmp_path: Path) -> None:
    import json

    run = make_run()
    secret = tmp_path / "secret.png"
    secret.write_bytes(b"\x89PNG not really")
    steps = (run / "steps.jsonl").read_text().splitlines()
    first = json.loads(steps[0])
    first["outcomes"][0]["frames"] = ["../secret.png"]
    (run / "steps.jsonl").write_text("\n".join([json.dumps(first), *steps[1:]]) + "\n")
    html = render_html(read_run_folder(run))
    assert "frame missing: ../secret.png" in html


def test_cli_writes_the_page(make_run: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = make_run()
    assert main(["report", str(run)]) == 0
    assert (run / "report.html").is_file() and "report:" in capsys.readouterr().out
    out = tmp_path / "pages" / "r.html"
    assert main(["report", str(run), "--out", str(out)]) == 0
    assert out.read_text().startswith("<!DOCTYPE html>")


def test_not_a_run_folder_is_explained(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ReportError, match="has no run.json"):
        write_report(tmp_path)
    assert main(["report", str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_empty_run_renders(tmp_path: Path) -> None:
    (tmp_path / "run.json").write_text('{"request": "go to the kitchen", "outcome": "error"}')
    html = render_html(read_run_folder(tmp_path))
    assert "no steps recorded" in html and "nothing was reported" in html and "badge bad" in html


def test_executor_frame_names_are_ordered(make_run: Callable[..., Path]) -> None:
    """The executor's names: before_CAM_SEQ.jpg, duringN_CAM_SEQ.jpg, after_...; absolute paths inside the
    run folder; sensory:// references when frames were not written."""
    import json
    import shutil

    run = make_run()
    src = run / "frames" / "0001_pick_and_place_before_front.png"
    names = ["after_front_000009.jpg", "during1_front_000005.jpg", "before_front_000001.jpg", "during0_front_000003.jpg"]
    for n in names:
        shutil.copy(src, run / "frames" / n)
    steps = (run / "steps.jsonl").read_text().splitlines()
    first = json.loads(steps[0])
    first["outcomes"][0]["frames"] = [str((run / "frames" / n).resolve()) for n in names] + ["sensory://wrist/7#after"]
    (run / "steps.jsonl").write_text("\n".join([json.dumps(first), *steps[1:]]) + "\n")
    html = render_html(read_run_folder(run))
    step1 = html[html.index('id="step-1"'):html.index('id="step-2"')]
    assert re.findall(r"<figcaption><b>([a-z0-9 ]+)</b>", step1) == ["before", "during 1", "during 2", "after", "after"]
    assert step1.count("data:image/jpeg;base64,") == 4 and "not saved (sensory://wrist/7#after)" in step1
