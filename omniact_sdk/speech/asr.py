"""Speech in through pocketsphinx (PyPI ``pocketsphinx``, extra ``speech``),
which ships an English acoustic model and dictionary. Recognition is biased by
a JSGF grammar built from the skills' sentence templates and the world's names
(:mod:`.grammar`); without one it falls back to the packaged language model."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Optional, Sequence, Union

from ..errors import require
from .audio import read_wav

if TYPE_CHECKING:
    from ..skills import SkillRegistry

SAMPLE_RATE = 16000


@dataclass
class Transcript:
    text: str
    seconds: float  # decoding time
    audio_seconds: float = 0.0


class PocketsphinxRecognizer:
    """Offline recognizer. ``grammar`` is JSGF text; ``None`` uses the general
    language model (much less accurate for commands)."""

    #: Beams and an HMM cap that keep grammar search near real time on a small CPU.
    DECODER_OPTIONS: dict[str, Any] = {"beam": 1e-48, "wbeam": 1e-30, "maxhmmpf": 15000, "bestpath": False}

    def __init__(self, grammar: Optional[str] = None, **decoder_options: Any) -> None:
        ps = require("pocketsphinx", distribution="omniact-sdk", extra="speech")
        ps.set_loglevel("FATAL")
        self._ps = ps
        options = {**self.DECODER_OPTIONS, **decoder_options}
        self.decoder = ps.Decoder(samprate=SAMPLE_RATE, loglevel="FATAL", **options)
        self.grammar = grammar
        if grammar is not None:
            self.decoder.add_jsgf_string("omniact", grammar)
            self.decoder.activate_search("omniact")

    # -- vocabulary ----------------------------------------------------------
    def known(self, word: str) -> bool:
        return self.decoder.lookup_word(word) is not None

    def add_compound(self, word: str) -> bool:
        """Add an unknown word made of two known ones ("pillbox" = "pill" + "box")."""
        for i in range(3, len(word) - 2):
            a, b = self.decoder.lookup_word(word[:i]), self.decoder.lookup_word(word[i:])
            if a and b:
                self.decoder.add_word(word, f"{a} {b}", True)
                return True
        return False

    @classmethod
    def for_planner(cls, registry: "SkillRegistry", world: Optional[Mapping[str, Sequence[str]]] = None, *,
                    phrases: Sequence[str] = (), planner: Any = None,
                    **decoder_options: Any) -> "PocketsphinxRecognizer":
        """A recognizer whose grammar covers what the intent planner understands."""
        from ..planners.intent import IntentPlanner
        from .grammar import GrammarBuilder

        planner = planner or IntentPlanner()
        matcher = planner.matcher(registry, world)
        rec = cls(**decoder_options)
        builder = GrammarBuilder(matcher, rec.known, rec.add_compound, phrases)
        grammar = builder.build()
        rec.grammar = grammar
        rec.decoder.add_jsgf_string("omniact", grammar)
        rec.decoder.activate_search("omniact")
        rec.dropped_words = sorted(builder.dropped)  # type: ignore[attr-defined]
        return rec

    # -- recognition -------------------------------------------------------
    def transcribe_pcm(self, pcm: bytes) -> Transcript:
        """16 kHz mono 16-bit PCM -> text."""
        started = time.perf_counter()
        self.decoder.start_utt()
        self.decoder.process_raw(pcm, full_utt=True)
        self.decoder.end_utt()
        hyp = self.decoder.hyp()
        text = hyp.hypstr if hyp is not None else ""
        return Transcript(text=text.strip(), seconds=time.perf_counter() - started,
                          audio_seconds=len(pcm) / 2 / SAMPLE_RATE)

    def transcribe_wav(self, path: Union[str, Path]) -> Transcript:
        return self.transcribe_pcm(read_wav(path, rate=SAMPLE_RATE))

    def transcribe_stream(self, chunks: Iterable[bytes]) -> Iterable[Transcript]:
        """Utterances from a stream of 16 kHz PCM chunks (microphone or file),
        split at pauses by pocketsphinx's voice-activity endpointer."""
        endpointer = self._ps.Endpointer(sample_rate=SAMPLE_RATE)
        frame_bytes = endpointer.frame_bytes
        buffer = b""
        speech: list[bytes] = []
        for chunk in chunks:
            buffer += chunk
            while len(buffer) >= frame_bytes:
                frame, buffer = buffer[:frame_bytes], buffer[frame_bytes:]
                out = endpointer.process(frame)
                if out is not None:
                    speech.append(out)
                if speech and not endpointer.in_speech:
                    yield self.transcribe_pcm(b"".join(speech))
                    speech = []
        if speech:
            yield self.transcribe_pcm(b"".join(speech))

    def listen(self, *, device: Any = None, seconds: float = 10.0) -> Transcript:
        """Record from the microphone (PortAudio through ``sounddevice``) until a
        pause ends the first utterance or ``seconds`` pass."""
        sd = require("sounddevice", distribution="omniact-sdk", extra="speech")

        def chunks() -> Iterable[bytes]:
            deadline = time.monotonic() + seconds
            with sd.RawInputStream(samplerate=SAMPLE_RATE, channels=1, dtype="int16", device=device,
                                   blocksize=480) as stream:
                while time.monotonic() < deadline:
                    data, _ = stream.read(480)
                    yield bytes(data)

        for transcript in self.transcribe_stream(chunks()):
            return transcript
        return Transcript(text="", seconds=0.0)
