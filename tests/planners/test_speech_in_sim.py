"""Speech round trip in the simulator: the paper's L3 navigation request is
synthesised with espeak-ng, recognised offline, planned, executed on the MuJoCo
home with the simulated household, scored against the oracle, and the report
is spoken to a WAV file."""

from __future__ import annotations

import shutil
import wave

import pytest

pytestmark = [
    pytest.mark.sim,
    pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed (apt-get install espeak-ng)"),
]


def test_spoken_request_is_executed_in_sim_and_the_report_spoken(tmp_path):
    pytest.importorskip("pocketsphinx", reason="pip install 'omniact-sdk[speech]'")
    from omniact_sdk.commands.run import transcribe
    from omniact_sdk.speech import EspeakTTS, WavSpeechOut
    from omniact_bench.tasks.loader import load_suite
    from omniact_bench.tasks.runner import TaskRunner

    suite = load_suite()
    task = suite.task("n-l3-rain-umbrella")
    tts = EspeakTTS(rate=150)
    from omniact_sdk.config import load_deployment
    from omniact_sdk.runtime import Runtime

    with Runtime(load_deployment("embedded")) as rt:  # the grammar comes from the deployment's real skills and names
        registry, world = rt.registry, rt.world_names()
    heard = transcribe(str(tts.synthesize(task.request, tmp_path / "request.wav")), registry, world)
    assert "umbrella" in heard and "entrance light" in heard

    spoken = WavSpeechOut(tmp_path / "spoken", tts)
    with TaskRunner(suite, config="full", runs_root=tmp_path / "runs", speech_out=spoken) as runner:
        record = runner.run(task, 1, request=heard)  # run 1: the umbrella has been taken away
    assert record.score.e2e, [c.why for s in record.score.subtasks for c in s.checks if not c.passed]
    assert spoken.files and "umbrella is not at the entrance" in spoken.messages[-1].lower()
    with wave.open(str(spoken.files[-1])) as w:
        assert w.getnframes() / w.getframerate() > 2.0
