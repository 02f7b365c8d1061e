"""Fixtures of the analysis tests (signals in slosh_signals.py)."""

from __future__ import annotations

import pytest

from sloshlab.analysis import Series
from tests.analysis.slosh_signals import oscillator_series


@pytest.fixture
def model_series() -> Series:
    """A 500 Hz sloshing-like model series [s, m]."""
    return oscillator_series()
