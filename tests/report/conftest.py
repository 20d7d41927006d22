"""A hand-made run folder in the format RunTrace writes (a few generated PNGs)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Callable

import pytest


def _png(path: Path, shade: int) -> None:
    import numpy as np

    from omniact_sdk.models.images import encode_png

    img = np.zeros((48, 64, 3), dtype=np.uint8)
    img[..., 0] = shade
    img[:, :, 1] = np.linspace(0, 255, 64, dtype=np.uint8)[None, :]
    path.write_bytes(encode_png(img))


def _outcome(action: str, params: dict[str, Any], code: str, message: str, *, frames: list[str] = (),
             verdict: Any = None, state_update: str = "", data: Any = None) -> dict[str, Any]:
    return {"call": {"step_number": 1, "agent": "", "location": "", "action": action, "action_type": None,
                     "parameters": params},
            "result": {"code": code, "message": message, "data": data or {}},
            "verdict": verdict, "state_update": state_update, "frames": list(frames)}


@pytest.fixture
def make_run(tmp_path: Path) -> Callable[..., Path]:
    def make(request: str = "Pick up the pillbox from the tray and put it into the basket.", *,
             score: Any = None, torn: bool = False) -> Path:
        run = tmp_path / "run"
        (run / "frames").mkdir(parents=True)
        refs = []
        for i, phase in enumerate(("before", "during", "after")):
            ref = f"frames/0001_pick_and_place_{phase}_front.png"
            _png(run / ref, 60 * i)
            refs.append(ref)
        retry = [f"frames/0003_pick_and_place_{p}_front.png" for p in ("before", "after")]
        for i, ref in enumerate(retry):
            _png(run / ref, 200 - 50 * i)
        t = time.time()
        verdict_bad = {"observed_changes": ["the gripper closed on nothing"], "objects_moved_or_removed": [],
                       "contradicts_requested_action": True, "state_update": "the pillbox is still in the tray",
                       "confidence": "high"}
        verdict_ok = {"observed_changes": ["the pillbox moved from the tray into the basket"],
                      "contradicts_requested_action": False, "state_update": "the pillbox is in the basket",
                      "confidence": "medium"}
        pick = {"item_name": "pillbox", "source": "tray", "target": "basket"}
        steps = [
            {"step_number": 1, "t_start": t, "t_end": t + 2.1, "memory_tokens": 412,
             "planner_step": {"current_step_analysis": {"task_progress": "nothing done yet",
                                                        "next_action_reasoning": "clause \"pick up the pillbox\""},
                              "next_step": None, "needs_human_input": False, "user_question": None},
             "validation_error": None,
             "outcomes": [_outcome("pick_and_place", pick, "PREEMPTED", "halted: the grasp missed", frames=refs,
                                   verdict=verdict_bad, state_update="the pillbox is still in the tray")]},
            {"step_number": 2, "t_start": t + 2.2, "t_end": t + 2.3, "memory_tokens": 530,
             "planner_step": {"current_step_analysis": {"next_action_reasoning": "observe before retrying"}},
             "validation_error": None,
             "outcomes": [_outcome("get_observation", {"target": "pillbox"}, "OK", "the pillbox is visible",
                                   data={"visible_objects": ["pillbox", "sponge"]})]},
            {"step_number": 3, "t_start": t + 2.4, "t_end": t + 4.0, "memory_tokens": 566,
             "planner_step": {"current_step_analysis": {"next_action_reasoning": "retry (attempt 2)"}},
             "validation_error": None,
             "outcomes": [_outcome("pick_and_place", pick, "OK", "placed the pillbox into the basket",
                                   frames=retry, verdict=verdict_ok)]},
            {"step_number": 4, "t_start": t + 4.1, "t_end": t + 4.2, "memory_tokens": 590,
             "planner_step": {"current_step_analysis": {}}, "validation_error": "unknown skill 'fly'",
             "outcomes": []},
            {"step_number": 5, "t_start": t + 4.3, "t_end": t + 4.4, "memory_tokens": 601,
             "planner_step": {"current_step_analysis": {"next_action_reasoning": "report"}},
             "validation_error": None,
             "outcomes": [_outcome("speak", {"message": "The pillbox is in the basket."}, "OK", "said it")]},
        ]
        lines = [json.dumps(s) for s in steps]
        if torn:
            lines.append('{"step_number": 6, "t_start"')
        (run / "steps.jsonl").write_text("\n".join(lines) + "\n", encoding="utf-8")
        meta = {"request": request, "started": "2026-12-13T09:15:00.000+00:00",
                "finished": "2026-12-13T09:15:04.500+00:00", "outcome": "done",
                "final_report": "The pillbox is in the basket.", "steps": 5,
                "config": {"planner": "intent", "monitor": "fast"}, "task_id": "m-l1-pillbox-to-basket",
                "score": score}
        (run / "run.json").write_text(json.dumps(meta), encoding="utf-8")
        return run

    return make
