"""Speech out through espeak-ng (Debian package ``espeak-ng``): to a WAV file or
straight to the audio device. ``speech_out`` adapts it to the core ``speak``
skill's output channel (``ctx.resources["speech_out"]``)."""

from __future__ import annotations

import shutil
import subprocess
import threading
from pathlib import Path
from typing import Callable, Optional, Union

from ..errors import OmniActError


class SpeechError(OmniActError):
    """Speech synthesis or recognition failed (the message says what to install or check)."""


class EspeakTTS:
    """``voice`` is an espeak-ng voice (``en-us``, ``en-gb``...), ``rate`` words per minute."""

    def __init__(self, *, voice: str = "en-us", rate: int = 160, pitch: int = 50, binary: str = "espeak-ng",
                 timeout: float = 60.0) -> None:
        self.voice = voice
        self.rate = int(rate)
        self.pitch = int(pitch)
        self.timeout = timeout
        found = shutil.which(binary)
        if found is None:
            raise SpeechError(f"{binary} is not installed; install it with: apt-get install -y espeak-ng")
        self.binary = found

    def _args(self) -> list[str]:
        return [self.binary, "-v", self.voice, "-s", str(self.rate), "-p", str(self.pitch)]

    def synthesize(self, text: str, path: Union[str, Path]) -> Path:
        """Write ``text`` as speech to a WAV file."""
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        self._run(self._args() + ["-w", str(out), "--stdin"], text)
        if not out.exists() or out.stat().st_size <= 44:
            raise SpeechError(f"espeak-ng wrote no audio to {out}")
        return out

    def say(self, text: str) -> None:
        """Speak ``text`` on the default audio device."""
        self._run(self._args() + ["--stdin"], text)

    def _run(self, args: list[str], text: str) -> None:
        try:
            done = subprocess.run(args, input=text.encode("utf-8"), capture_output=True, timeout=self.timeout)
        except subprocess.TimeoutExpired:
            raise SpeechError(f"espeak-ng did not finish within {self.timeout:g} s") from None
        if done.returncode != 0:
            raise SpeechError(f"espeak-ng failed ({done.returncode}): {done.stderr.decode(errors='replace')[:300]}")


class WavSpeechOut:
    """An output channel for ``speak``: each message becomes the next numbered
    WAV file in ``folder`` (``speech-001.wav``...). ``files`` lists them."""

    def __init__(self, folder: Union[str, Path], tts: Optional[EspeakTTS] = None, *, prefix: str = "speech") -> None:
        self.folder = Path(folder)
        self.tts = tts or EspeakTTS()
        self.prefix = prefix
        self.files: list[Path] = []
        self.messages: list[str] = []
        self._lock = threading.Lock()

    def __call__(self, message: str) -> Path:
        with self._lock:
            path = self.folder / f"{self.prefix}-{len(self.files) + 1:03d}.wav"
            self.files.append(path)
            self.messages.append(message)
        return self.tts.synthesize(message, path)


def speech_out(target: Union[str, Path, None] = None, **tts_options: object) -> Callable[[str], object]:
    """A ``speech_out`` channel: WAV files under ``target``, or the audio device when None."""
    tts = EspeakTTS(**tts_options)  # type: ignore[arg-type]
    if target is None:
        return tts.say
    return WavSpeechOut(target, tts)
