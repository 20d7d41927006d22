"""Times of day as people say them when a rule holds."""

from __future__ import annotations

import pytest

from omniact_sdk.nlu.times import find_window


@pytest.mark.parametrize("text, after, before", [
    ("no music after 10 pm", 22 * 60, 6 * 60),          # an evening start runs through the night
    ("no music after ten at night", 22 * 60, 6 * 60),
    ("no music after ten", 22 * 60, 6 * 60),            # a bare hour after "after" is the evening
    ("past 22:00 keep it quiet", 22 * 60, 6 * 60),
    ("after half past nine in the evening", 21 * 60 + 30, 6 * 60),
    ("never after midnight", 0, 6 * 60),
    ("no music before 8 am", None, 8 * 60),
    ("not before seven", None, 7 * 60),
    ("not before midnight", None, 24 * 60),
    ("between 22:00 and 07:00", 22 * 60, 7 * 60),
    ("from 9 to 5 the study is quiet", 9 * 60, 17 * 60),
    ("after 3 pm", 15 * 60, None),                      # an afternoon start ends with the day
])
def test_windows(text: str, after: int, before: int) -> None:
    w = find_window(text)
    assert (w.after, w.before) == (after, before)


def test_the_rest_is_the_request_without_the_time() -> None:
    w = find_window("Please never play music after 10 pm, the neighbours complain.")
    assert w.rest == "Please never play music, the neighbours complain."


def test_no_time_no_window() -> None:
    w = find_window("play music at volume 25")
    assert (w.after, w.before, w.rest) == (None, None, "play music at volume 25")
