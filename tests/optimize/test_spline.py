"""The smooth spline law (``design/spline.py``): its definition and its limits."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sloshlab.design import DesignOptions, DesignPath
from sloshlab.design.ocp import KnotLaw
from sloshlab.design.optimize import _padded, _realise, evaluate_candidates
from sloshlab.design.spline import SplineLaw, spline_from_law
from sloshlab.design.tilt import smoothing_samples
from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot
from sloshlab.sloshing.tray import lab_tray_2025
from tests.optimize.conftest import Q_START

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


@settings(deadline=None, max_examples=40)
@given(coef=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=8))
def test_a_tilt_profile_stays_within_its_coefficients(coef: list[float]) -> None:
    """k(s), a clamped B-spline: in the coefficients' hull, its end values at the ends."""
    law = SplineLaw(1.2, (1.0, 2.0, 1.0), tilt_profile=tuple(coef))
    s = np.linspace(-0.1, 1.1, 301)  # outside [0, 1]: clipped to the ends
    k = law.tilt_factors(s)
    assert bool((k >= min(coef) - 1e-12).all() and (k <= max(coef) + 1e-12).all())
    assert k[0] == pytest.approx(coef[0], abs=1e-12)
    assert k[-1] == pytest.approx(coef[-1], abs=1e-12)
    assert law.scaled(2.0).tilt_profile == tuple(coef)


def test_tilt_profile_errors() -> None:
    with pytest.raises(ConfigError, match="tilt_profile"):
        SplineLaw(1.0, (1.0, 1.0), tilt_profile=(0.5, 1.2))
    with pytest.raises(ConfigError, match="tilt_profile"):
        SplineLaw(1.0, (1.0, 1.0), tilt_profile=(0.5,))
    with pytest.raises(ConfigError, match="tilt_profile"):
        SplineLaw(1.0, (1.0, 1.0)).tilt_factors(np.zeros(3))
    for bad in (
        {"tilt_knots": 3},  # no tilt
        {"tilt_knots": 1, "tilt": 0.5},
        {"tilt_knots": 3, "tilt": 0.5, "shape": "ocp"},
        {"tilt_knots": 3, "tilt": 0.5, "tilt_free": True},
    ):
        opts = {"shape": "spline", **bad}
        with pytest.raises(ConfigError, match="tilt_knots"):
            DesignOptions(**opts)  # type: ignore[arg-type]


def test_a_tilt_profile_scales_the_tilt_angle_by_k_of_the_progress() -> None:
    """The tilted motion with k(s) tilts by k(s(t)) times the full angle, per sample."""
    robot = get_robot("smartsix")
    u = np.linspace(0.0, 1.0, 150)[:, None]
    q = Q_START + u * np.array([-0.6, 0.0, 0.0, 0.0, 0.0, -0.4])
    tray = lab_tray_2025()
    path = DesignPath.from_joints(robot, q, tray.flange2tcp)
    opts = DesignOptions(shape="spline", tilt=1.0, tilt_smoothing=0.02)
    prof = (0.2, 0.9, 0.9, 0.2, 0.6)
    full = SplineLaw(1.5, (1.0, 2.0, 2.0, 1.0))
    varying = SplineLaw(1.5, full.weights, tilt_profile=prof)
    mo = _realise(path, [full, varying], opts, settle=0.0, tray=tray)
    assert mo.tilt is not None
    lead = smoothing_samples(opts.tilt_smoothing, opts.dt)
    s = _padded([full], opts.dt, 0.0, lead=lead)[0][0]
    big = np.abs(mo.tilt[0]) > 1e-3
    assert int(big.sum()) > 100
    np.testing.assert_allclose(
        mo.tilt[1][big] / mo.tilt[0][big], varying.tilt_factors(s)[big], rtol=1e-9
    )
    # a constant profile is the constant factor
    half = SplineLaw(1.5, full.weights, tilt_profile=(0.5, 0.5, 0.5))
    ev = evaluate_candidates(
        path, tray, [half, full], replace(opts, tilt=0.5), sloshing=False
    )
    assert ev[0].accel_ratio == pytest.approx(ev[1].accel_ratio, rel=1e-9)
    assert ev[0].speed_ratio == pytest.approx(ev[1].speed_ratio, rel=1e-9)
