"""The smooth spline law (``design/spline.py``): its definition and its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.design.ocp import KnotLaw
from sloshlab.design.spline import SplineLaw, spline_from_law
from sloshlab.errors import ConfigError

DT = 0.002


@settings(deadline=None)
@given(
    total=st.floats(0.3, 4.0),
    weights=st.lists(st.floats(0.05, 20.0), min_size=2, max_size=14),
)
def test_a_spline_law_is_rest_to_rest_monotone_and_smooth(
    total: float, weights: list[float]
) -> None:
    law = SplineLaw(total, tuple(weights))
    s, sd, sdd = law.profile(DT)
    assert s.shape[0] == math.ceil(total / DT - 1e-9) + 1
    assert s[0] == 0.0 and s[-1] == 1.0 and sd[0] == 0.0 and sd[-1] == 0.0
    assert bool((np.diff(s) >= -1e-12).all()) and bool((sd >= -1e-9).all())
    # the rates are those of s: trapezoid integrals
    np.testing.assert_allclose(
        np.concatenate([[0.0], np.cumsum((sd[1:] + sd[:-1]) / 2) * DT]),
        s,
        atol=1e-3,
    )
    # zero acceleration and jerk at both ends: s_ddot starts like t^2
    early = sdd[: max(2, s.shape[0] // 200)]
    scale = float(np.abs(sdd).max())
    assert float(np.abs(early).max()) <= 0.05 * scale
    # scaling: accelerations times lam, duration / sqrt(lam)
    fast = law.scaled(4.0)
    assert fast.total == pytest.approx(total / 2)


def test_coefficients_and_errors() -> None:
    law = SplineLaw(1.0, (1.0, 1.0, 2.0))
    c = law.coefficients()
    np.testing.assert_allclose(c, [0, 0, 0, 0, 0.25, 0.5, 1, 1, 1, 1])
    with pytest.raises(ConfigError, match="duration"):
        SplineLaw(0.0, (1.0, 1.0))
    with pytest.raises(ConfigError, match="weights"):
        SplineLaw(1.0, (1.0, -1.0))


def test_a_spline_fitted_to_a_law_follows_it() -> None:
    """The Greville fit of a smooth law: the same duration, close progress."""
    knots = np.linspace(0.0, 1.0, 21)
    b = np.sin(np.pi * knots) ** 2 * 4.0
    b[0] = b[-1] = 0.0
    b[1:-1] = np.maximum(b[1:-1], 1e-3)
    law = KnotLaw(tuple(knots), tuple(b))
    fit = spline_from_law(law, DT, 12)
    s0 = law.profile(DT)[0]
    s1 = fit.profile(DT)[0]
    assert s1.shape == s0.shape
    assert float(np.abs(s1 - s0).max()) < 0.03
