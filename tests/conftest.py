"""Shared fixtures. Data from ../shared is for tests only; the product never needs it."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (a suite that passes on a fresh
# clone passes twice in a row); HYPOTHESIS_PROFILE=explore draws new ones, to hunt.
settings.register_profile("sloshlab", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "sloshlab"))

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("SLOSHLAB_SHARED", REPO.parent / "shared"))
MATRIX = SHARED / "data" / "matrix"


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded random generator."""
    return np.random.default_rng(20261214)


@pytest.fixture(scope="session")
def matrix_dir() -> Path:
    """The lab's MATRIX data set (../shared/data/matrix); fails loudly if absent."""
    if not MATRIX.is_dir():
        msg = (
            f"lab data not found at {MATRIX}; set SLOSHLAB_SHARED to the shared/ folder"
        )
        raise FileNotFoundError(msg)
    return MATRIX
