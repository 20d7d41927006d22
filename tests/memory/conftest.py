from __future__ import annotations

import pytest

T0 = 1772438400.0  # 2026-03-02 08:00Z


@pytest.fixture
def t0() -> float:
    return T0


@pytest.fixture(scope="module")
def reader():
    """The durable-statement reader on the shipped MiniLM model (skips where it is missing)."""
    pytest.importorskip("numpy")
    from omniact_sdk.memory.durable import DurableReader
    from omniact_sdk.nlu.encoder import MiniLMEncoder, ModelMissing

    try:
        return DurableReader(MiniLMEncoder())
    except ModelMissing as exc:
        pytest.skip(str(exc))
