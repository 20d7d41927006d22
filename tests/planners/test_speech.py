"""Speech round trip: a request synthesised with espeak-ng, recognised by
pocketsphinx under a grammar built from the skill templates, planned and run
in the planner's closed loop, and the report spoken to a WAV file."""

from __future__ import annotations

import importlib.util
import shutil
import wave
from pathlib import Path
from typing import Any

import pytest

from omniact_sdk.planners.intent import IntentPlanner

pytestmark = [
    pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed (apt-get install espeak-ng)"),
    pytest.mark.skipif(importlib.util.find_spec("pocketsphinx") is None,
                       reason="pocketsphinx not installed (pip install 'omniact-sdk[speech]')"),
]

L3 = ("Check whether it is going to rain today, turn on the entrance light, go to the entrance area and "
      "check whether the umbrella is still there, then report the result to me.")


@pytest.fixture(scope="module")
def recognizer(paper_registry: Any) -> Any:
    from omniact_sdk.speech.asr import PocketsphinxRecognizer
    from omniact_sdk.testing.paper_world import paper_world

    return PocketsphinxRecognizer.for_planner(paper_registry, paper_world())


def test_round_trip_speech_to_plan_to_spoken_report(tmp_path: Path, recognizer: Any, registry: Any, loop: Any,
                                                    make_home: Any) -> None:
    from omniact_sdk.speech import EspeakTTS, WavSpeechOut

    tts = EspeakTTS(rate=150)
    request_wav = tts.synthesize(L3, tmp_path / "request.wav")
    heard = recognizer.transcribe_wav(request_wav).text
    assert "entrance light" in heard and "umbrella" in heard

    home = make_home()
    home.where["umbrella"] = "bedroom"
    trace = loop(IntentPlanner(), heard, registry, home)
    assert [c.action for c in trace.calls] == ["query_weather_api", "control_light", "navigate_to",
                                               "get_observation", "speak"]
    out = WavSpeechOut(tmp_path / "spoken", tts)
    report_wav = out(trace.spoken[-1])
    with wave.open(str(report_wav)) as w:
        assert w.getnframes() / w.getframerate() > 2.0  # a real spoken sentence, not an empty file
    assert "umbrella is not at the entrance" in out.messages[0]
    # and the spoken report is intelligible to the same kind of recogniser
    from omniact_sdk.speech.asr import PocketsphinxRecognizer

    general = PocketsphinxRecognizer()
    assert general.transcribe_wav(report_wav).text != ""


def test_grammar_covers_templates_and_world_names(recognizer: Any) -> None:
    grammar = recognizer.grammar
    assert grammar.startswith("#JSGF V1.0;")
    for phrase in ("entrance light", "living room", "umbrella", "pillbox", "percent"):
        assert phrase in grammar
    assert "pillbox" not in recognizer.dropped_words  # compound added from "pill" + "box"


def test_stream_is_split_into_utterances(tmp_path: Path, recognizer: Any) -> None:
    from omniact_sdk.speech import EspeakTTS
    from omniact_sdk.speech.audio import read_wav

    pcm = read_wav(EspeakTTS(rate=150).synthesize("turn on the entrance light", tmp_path / "a.wav"))
    silence = b"\x00\x00" * 16000
    stream = silence + pcm + silence
    chunks = [stream[i:i + 3200] for i in range(0, len(stream), 3200)]
    texts = [t.text for t in recognizer.transcribe_stream(chunks)]
    assert texts and "entrance light" in texts[0]


def test_missing_espeak_says_what_to_install() -> None:
    from omniact_sdk.speech import EspeakTTS, SpeechError

    with pytest.raises(SpeechError, match="apt-get install -y espeak-ng"):
        EspeakTTS(binary="espeak-ng-not-here")
