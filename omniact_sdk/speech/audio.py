"""WAV in and out: 16-bit PCM, mono, resampled to what the recognizer wants."""

from __future__ import annotations

import wave
from pathlib import Path
from typing import Union


def read_wav(path: Union[str, Path], *, rate: int = 16000) -> bytes:
    """A WAV file as 16-bit mono PCM at ``rate`` Hz (raw bytes)."""
    import numpy as np

    with wave.open(str(path), "rb") as w:
        channels, width, src_rate = w.getnchannels(), w.getsampwidth(), w.getframerate()
        frames = w.readframes(w.getnframes())
    if width != 2:
        raise ValueError(f"{path}: {8 * width}-bit audio; only 16-bit PCM WAV is supported "
                         "(convert it with: sox IN.wav -b 16 OUT.wav)")
    samples = np.frombuffer(frames, dtype="<i2").astype(np.float64)
    if channels > 1:
        samples = samples.reshape(-1, channels).mean(axis=1)
    if src_rate != rate and len(samples):
        samples = resample(samples, src_rate, rate)
    return np.clip(np.round(samples), -32768, 32767).astype("<i2").tobytes()


def resample(samples: "object", src: int, dst: int) -> "object":
    """Band-limited resampling in the frequency domain (no aliasing when downsampling)."""
    import numpy as np

    x = np.asarray(samples, dtype=np.float64)
    n_out = int(round(len(x) * dst / src))
    spectrum = np.fft.rfft(x)
    keep = n_out // 2 + 1
    out = np.zeros(keep, dtype=complex)
    m = min(keep, len(spectrum))
    out[:m] = spectrum[:m]
    return np.fft.irfft(out, n_out) * (n_out / len(x))


def wav_duration(path: Union[str, Path]) -> float:
    with wave.open(str(path), "rb") as w:
        return w.getnframes() / float(w.getframerate())
