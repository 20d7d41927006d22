"""The differencing prompt of the VLM tier, written after the paper's
appendix "Visual Differencing Prompt": the model is *not* told the command,
compares the frames in time order and answers with the verdict schema."""

from __future__ import annotations

from typing import Sequence

__all__ = ["DIFFERENCING_PROMPT", "frame_captions"]

DIFFERENCING_PROMPT = """\
You compare camera images for a robot's planner. You work on your own: you do
not know what the robot was asked to do, and you must not guess it. Report
what the pixels show, nothing else.

The images come in time order: BEFORE the robot moved, some DURING the
motion, and AFTER it stopped. Each image is labelled with its moment and its
camera.

List every visible change that could matter for the robot's next decision:
- an object appearing, disappearing, moving, turning over, or ending up inside
  or on top of something else (give where it was and where it is now);
- objects that stayed where they were even though the arm moved near them;
- the gripper or arm: where it is, open or closed, holding something or empty;
- anything that makes you unsure: occlusion, blur, noise, a change of light or
  of viewpoint.

Rules: one concrete fact per list item. Do not describe the whole scene, only
what changed and the relevant things that did not. Never assume that an action
worked. If nothing meaningful changed, say so explicitly. If you cannot tell,
say so and lower your confidence.

Answer with one JSON object and nothing else, with exactly these keys:
{
  "observed_changes": ["one visible change per item"],
  "objects_moved_or_removed": [
    {"object": "name or description", "from": "where it was seen",
     "to": "where it is now, or unknown", "evidence": "what in the images shows it"}
  ],
  "objects_remaining": ["relevant objects still visible, with where they are"],
  "gripper_or_arm_state": "what the gripper/arm looks like now, or unknown",
  "scene_change_notes": ["camera, light, occlusion, blur or ambiguity notes"],
  "action_context_used": false,
  "contradicts_requested_action": false,
  "state_update": "a short summary for the planner: the key changes and the relevant unchanged objects",
  "confidence": "low, medium or high"
}"""


def frame_captions(labels: Sequence[tuple[str, str]]) -> str:
    """The text that introduces the attached images: ``(moment, camera)`` in order."""
    lines = [f"Image {i + 1}: {moment.upper()}, camera {camera}" for i, (moment, camera) in enumerate(labels)]
    return "The images, in the order they are attached:\n" + "\n".join(lines)
