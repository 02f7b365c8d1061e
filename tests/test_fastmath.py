"""The vectorised sincos kernel against numpy's libm-based sin and cos."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sloshlab._fastmath import sincos


@pytest.mark.parametrize("limit", [1e-8, 1.0, np.pi, 50.0, 1e5])
def test_sincos_matches_libm(limit: float, rng: np.random.Generator) -> None:
    x = rng.uniform(-limit, limit, 200_000)
    s, c = sincos(x)
    assert np.abs(s - np.sin(x)).max() < 5e-15
    assert np.abs(c - np.cos(x)).max() < 5e-15


def test_sincos_at_quadrant_boundaries() -> None:
    k = np.arange(-40, 41)
    x = np.concatenate(
        [
            k * np.pi / 4,
            np.nextafter(k * np.pi / 4, np.inf),
            np.nextafter(k * np.pi / 4, -np.inf),
        ]
    )
    s, c = sincos(x)
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=5e-15)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=5e-15)


@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_sincos_is_on_the_unit_circle(x: float) -> None:
    s, c = sincos(np.array([x]))
    assert abs(s[0] ** 2 + c[0] ** 2 - 1.0) < 1e-14
