"""A canned VLM server process per module and synthetic frames."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any, Iterator

import pytest


@pytest.fixture(scope="module")
def vlm_url() -> Iterator[str]:
    proc = subprocess.Popen([sys.executable, str(Path(__file__).with_name("vlm_server.py"))],
                            stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline() if proc.stdout else ""
        assert line.startswith("PORT "), f"server did not start: {line!r}"
        yield f"http://127.0.0.1:{int(line.split()[1])}/v1"
    finally:
        proc.terminate()
        proc.wait(timeout=5)


@pytest.fixture
def frames() -> dict[str, Any]:
    import time

    import numpy as np

    from omniact_sdk.hal.camera import Frame

    def make(level: int) -> dict[str, Any]:
        img = np.zeros((48, 64, 3), dtype=np.uint8)
        img[10:20, 10:20] = (240, 140, 25)
        img[30:40, 40 + level:50 + level] = (240, 140, 25)
        return {"front": Frame(image=img, timestamp=time.monotonic(), camera="front")}

    return {"before": make(0), "during": [make(5)], "after": make(10)}
