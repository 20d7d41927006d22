from __future__ import annotations

import numpy as np
import pytest

from omniact_sdk.hal.camera import Frame
from omniact_sdk.memory import EstimatingTokenCounter, Note, Preference, SensoryBuffer, UserRequest, parse_event
from omniact_sdk.memory.records import Category


def _frame(cam: str, ts: float, seq: int = 0) -> Frame:
    return Frame(image=np.zeros((4, 4, 3), dtype=np.uint8), timestamp=ts, camera=cam, seq=seq)


def test_sensory_fifo_is_bounded_per_camera_and_returns_references():
    buf = SensoryBuffer(maxlen=3)
    frames = [_frame("wrist", float(i), i) for i in range(5)]
    for f in frames:
        buf.push(f)
    buf.push(_frame("head", 0.5))
    assert buf.cameras() == ["head", "wrist"]
    assert buf.latest("wrist") is frames[-1]
    window = buf.window("wrist", since=3.0)
    assert [f.seq for f in window] == [3, 4]
    assert window[0].image is frames[3].image  # no copy of the pixels
    assert [f.seq for f in buf.recent("wrist", 10)] == [2, 3, 4]
    assert buf.latest("missing") is None and buf.window("missing", 0) == []
    assert len(buf) == 4


def test_sensory_age_bound_and_order():
    buf = SensoryBuffer(maxlen=100, max_age_s=1.0)
    for i in range(10):
        buf.push(_frame("c", i * 0.25))
    assert [f.timestamp for f in buf.window("c", 0)] == [1.25, 1.5, 1.75, 2.0, 2.25]
    with pytest.raises(ValueError, match="capture order"):
        buf.push(_frame("c", 0.0))


def test_estimator_is_additive_and_close_to_bpe_on_plain_english():
    c = EstimatingTokenCounter()
    a, b = "Turn on the kitchen light at 80%.", "Then check the umbrella_stand."
    assert c.count(a + "\n" + b) == c.count(a) + c.count(b)
    assert c.count("") == 0
    assert c.count("restocked") == 2 and c.count("the") == 1 and c.count("123456") == 2
    # cl100k_base gives 33 tokens for this sentence (measured with a real BPE, see docs/memory.md)
    text = ("Please remember that my father uses a wheelchair, so keep the hallway clear and never leave "
            "boxes near the entrance door when he visits on Sunday at 10:30.")
    assert 33 * 0.8 <= c.count(text) <= 33 * 1.2


def test_events_round_trip_through_json_and_render_with_absolute_time():
    e = Preference(content="no sugar", category="hard_preferences", timestamp=1772438400.0)
    assert e.category is Category.HARD_PREFERENCE
    again = parse_event(e.model_dump_json())
    assert again == e
    assert again.render() == "[2026-03-02 08:00Z] remembered hard preference (user): no sugar"
    long = UserRequest(text="Bring the tea. " * 20 + "I never drink it hot.", timestamp=0)
    assert "I never drink it hot." in long.brief() and len(long.brief()) < len(long.render())
    with pytest.raises(ValueError):
        Note(text="")
    with pytest.raises(ValueError, match="unknown memory category"):
        Preference(content="x", category="gossip")
