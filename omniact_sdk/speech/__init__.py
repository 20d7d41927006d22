"""Speech in (pocketsphinx, biased by the planner's templates) and out (espeak-ng)."""

from .tts import EspeakTTS, SpeechError, WavSpeechOut, speech_out

__all__ = ["EspeakTTS", "SpeechError", "WavSpeechOut", "speech_out"]
