from __future__ import annotations

import pytest

T0 = 1772438400.0  # 2026-03-02 08:00Z


@pytest.fixture
def t0() -> float:
    return T0
