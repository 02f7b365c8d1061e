"""FIR trajectory generator: reference values, batch vs streaming, ruckig oracle."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.errors import ConfigError, ShapeError
from sloshlab.trajectory import (
    FirStreamer,
    design_fir,
    fir_filter,
    fir_time_constants,
    fir_trajectory,
    fir_via_points,
    spline_time_constants,
    trapezoidal_time_constants,
)


def test_time_constants_reference_example_1() -> None:
    # BuildTrajectoryGenerator.m header example (reference sloshing_models.md §7.1)
    T = fir_time_constants([1, 10, 3, 0.4, 0.4, 4])
    np.testing.assert_allclose(
        T, [2.4502, 1.6002, 0.8501, 0.7501, 0.1], rtol=0, atol=5e-5
    )
    assert sum(T) == pytest.approx(5.7506, abs=1e-4)


def test_time_constants_reference_example_2_with_frequencies() -> None:
    T = fir_time_constants([0.03, 0.1, 1], [20, 127])
    np.testing.assert_allclose(T, [0.31416, 0.1, 0.04947], rtol=0, atol=5e-6)
    assert sum(T) == pytest.approx(0.46363, abs=1e-5)


@pytest.mark.parametrize(
    ("s", "duration"), [(1.2, 1.364), (1.4, 1.538), (1.5, 1.622), (1.6, 1.706)]
)
def test_straight_line_durations(s: float, duration: float) -> None:
    # MATRIX straight-line tests, draft S7 Table II (1.36/1.54/1.62/1.71 s), 3-decimal values
    # from the reference's independent re-implementation.
    d = design_fir([0.5, 5 / s, 10 / s**2, 60 / s**3, 200 / s**4], [18.9612], dt=0.002)
    assert d.duration == pytest.approx(duration, abs=1e-9)


def test_thesis_laws() -> None:
    assert trapezoidal_time_constants(2.0) == (1.0, 0.5, 0.5)
    assert spline_time_constants(1.5, 3) == (0.5, 0.5, 0.5)


def test_rest_to_rest_properties(rng: np.random.Generator) -> None:
    for _ in range(10):
        h = rng.uniform(-2, 2, size=4)
        T3 = rng.uniform(0.01, 0.1)
        T2 = T3 + rng.uniform(0, 0.2)
        T = [T2 + T3 + rng.uniform(0, 0.5), T2, T3]  # T1 >= T2 + T3: bounds attained
        for mode in ("exact", "discrete"):
            tr = fir_trajectory(h, T, dt=0.002, start=rng.normal(size=4), mode=mode)
            q = tr.q
            np.testing.assert_allclose(q[-1] - q[0], h, rtol=0, atol=1e-12)
            # at rest at both ends; the top (n-th) derivative at the last sample is its
            # value on the final interval, so only orders 1..n-1 vanish there
            assert np.all(tr.derivatives[1:, 0] == 0) and np.all(
                np.abs(tr.derivatives[1:-1, -1]) < 1e-9
            )
            N = tr.design.n_taps
            # peak velocity h / (N1 dt) (thesis eq. 2.35), attained as T1 >= T2 + T3
            np.testing.assert_allclose(
                tr.peaks()[1], np.abs(h) / (N[0] * 0.002), rtol=1e-9
            )
        # discrete mode: the derivatives are exact backward differences of the samples
        for j in range(1, tr.derivatives.shape[0]):
            np.testing.assert_allclose(
                tr.derivatives[j, 1:],
                np.diff(tr.derivatives[j - 1], axis=0) / 0.002,
                rtol=1e-9,
                atol=1e-9 * np.abs(tr.derivatives[j]).max(),
            )
        assert tr.t.size == N.sum() + 1
        assert np.isfinite(tr.derivatives).all()


def _continuous_cascade(
    t: np.ndarray, h: float, T: list[float], order: int
) -> np.ndarray:
    """Derivative `order` of a step through boxcars T_i (truncated-power closed form).

    q(t) = h / (n! prod T) * sum over subsets S of (-1)^|S| (t - sum_S T)_+^n (B-spline
    identity), independent of the filter implementation.
    """
    from itertools import combinations
    from math import factorial, prod

    n = len(T)
    p = n - order
    out = np.zeros_like(t)
    for k in range(n + 1):
        for S in combinations(T, k):
            x = np.maximum(t - sum(S), 0.0)
            out += (-1) ** k * (x**p if p > 0 else (x > 0).astype(float))
    return h * out / (factorial(p) * prod(T))


def test_exact_mode_samples_the_continuous_cascade() -> None:
    dt = 0.002
    T = [0.5, 0.2, 0.1, 0.04]  # multiples of dt
    tr = fir_trajectory(0.7, T, dt=dt)
    assert tr.duration == pytest.approx(sum(T), abs=1e-12)
    for j in range(4):
        ref = _continuous_cascade(tr.t, 0.7, T, j)
        np.testing.assert_allclose(
            tr.derivatives[j, :, 0], ref, rtol=0, atol=1e-11 * max(1, np.abs(ref).max())
        )
    # the top derivative at sample k is its value on ((k - 1) dt, k dt]
    mid = _continuous_cascade(tr.t[1:] - dt / 2, 0.7, T, 4)
    np.testing.assert_allclose(
        tr.derivatives[4, 1:, 0], mid, rtol=0, atol=1e-9 * np.abs(mid).max()
    )


def test_batch_and_streaming_agree(rng: np.random.Generator) -> None:
    # random staircase of via-points, 5 filters: all derivatives to 1e-12
    ref = np.repeat(rng.uniform(-1, 1, size=(12, 3)), 80, axis=0)
    T = [0.31, 0.12, 0.05, 0.026, 0.01]
    for mode in ("exact", "discrete"):
        batch = fir_filter(ref, T, dt=0.002, mode=mode)
        stream = FirStreamer(T, dt=0.002, initial=ref[0], mode=mode).run(ref)
        assert batch.shape == stream.shape == (6, ref.shape[0], 3)
        for j in range(6):
            np.testing.assert_allclose(
                stream[j],
                batch[j],
                rtol=0,
                atol=1e-12 * max(1.0, np.abs(batch[j]).max()),
            )
    # rest-to-rest: streaming a constant target gives fir_trajectory
    tr = fir_trajectory([0.7, -0.2], trapezoidal_time_constants(1.0))
    st = FirStreamer(trapezoidal_time_constants(1.0), initial=[0.0, 0.0]).run(
        np.tile([0.7, -0.2], (tr.t.size, 1))
    )
    np.testing.assert_allclose(st, tr.derivatives, rtol=0, atol=1e-12)


def test_via_points_by_superposition() -> None:
    T = (0.2, 0.1, 0.05)
    v = fir_via_points([0.0, 1.0, 0.4], T, segment_time=0.5)
    a = fir_trajectory(1.0, T)
    b = fir_trajectory(-0.6, T)
    k = 250  # second step 0.5 s later
    expect = np.zeros_like(v.derivatives[:, :, 0])
    expect[:, : a.t.size] += a.derivatives[:, :, 0]
    expect[0, a.t.size :] += 1.0
    expect[:, k : k + b.t.size] += b.derivatives[:, :, 0]
    np.testing.assert_allclose(v.derivatives[:, :, 0], expect, rtol=0, atol=1e-12)
    assert v.q[-1, 0] == pytest.approx(0.4, abs=1e-12)
    # explicit step times give the same trajectory
    w = fir_via_points([0.0, 1.0, 0.4], T, segment_time=[0.0, 0.5])
    np.testing.assert_array_equal(w.derivatives, v.derivatives)
    with pytest.raises(ConfigError, match="step times"):
        fir_via_points([0.0, 1.0, 0.4], T, segment_time=[0.5, 0.1])


def test_three_filter_duration_equals_ruckig_optimum(rng: np.random.Generator) -> None:
    import ruckig

    dt = 0.002
    checked = 0
    while checked < 15:
        h, v, a, j = (
            rng.uniform(0.2, 2.0),
            rng.uniform(0.3, 2.0),
            rng.uniform(1, 10),
            rng.uniform(20, 200),
        )
        T1, T2, T3 = h / v, v / a, a / j
        if not (T1 >= T2 + T3 and T2 >= T3):
            continue
        inp = ruckig.InputParameter(1)
        inp.current_position, inp.target_position = [0.0], [h]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
        traj = ruckig.Trajectory(1)
        assert ruckig.Ruckig(1).calculate(inp, traj) in (
            ruckig.Result.Working,
            ruckig.Result.Finished,
        )
        tr = fir_trajectory(h, fir_time_constants([h, v, a, j]), dt=dt)
        assert abs(sum(tr.design.time_constants) - traj.duration) < 1e-6
        assert (
            abs(tr.duration - traj.duration) <= 3 * dt
        )  # each filter rounds up by < 1 sample
        if checked == 0:
            # time constants that are whole samples (T = 1, 0.2, 0.1 s): equal to one sample
            (
                inp.target_position,
                inp.max_velocity,
                inp.max_acceleration,
                inp.max_jerk,
            ) = [1.2], [1.2], [6.0], [60.0]
            ruckig.Ruckig(1).calculate(inp, traj)
            exact = fir_trajectory(
                1.2, fir_time_constants([1.2, 1.2, 6.0, 60.0]), dt=dt
            )
            assert abs(exact.duration - traj.duration) < dt
        pk = tr.peaks()[:, 0]
        assert (
            pk[1] <= v * (1 + 1e-12)
            and pk[2] <= a * (1 + 1e-9)
            and pk[3] <= j * (1 + 1e-9)
        )
        checked += 1


def test_bad_input_errors() -> None:
    with pytest.raises(ConfigError, match=r"T\[1\]"):
        fir_trajectory(1.0, [0.5, -0.1])
    with pytest.raises(ConfigError, match="Nyquist"):
        design_fir([1, 1, 1], [2000.0], dt=0.002)
    with pytest.raises(ConfigError, match="v_max"):
        fir_time_constants([1, 0, 3])
    with pytest.raises(ShapeError, match="non-finite"):
        fir_filter([0.0, np.nan, 1.0], [0.1])
    fs = FirStreamer([0.1], initial=[0.0, 0.0])
    with pytest.raises(ShapeError, match="sample 0"):
        fs.step([1.0])
    with pytest.raises(ConfigError, match="dt"):
        fir_trajectory(1.0, [0.1], dt=0.0)


def test_a_six_axis_law_is_a_joint_trajectory() -> None:
    h = np.array([0.5, -0.2, 0.1, 0.0, 0.3, -1.0])
    law = fir_trajectory(h, trapezoidal_time_constants(1.0))
    jt = law.to_joint_trajectory()
    np.testing.assert_array_equal(jt.q, law.q)
    assert jt.qd is not None and jt.qdd is not None
    np.testing.assert_array_equal(jt.qd, law.qd)
    # rest to rest: q(0) = 0, q(T) = h, at rest at both ends
    np.testing.assert_allclose(jt.at(jt.t[-1]), h, rtol=0, atol=1e-12)
    assert np.abs(jt.qd[[0, -1]]).max() < 1e-12
    with pytest.raises(ShapeError, match="1 axes is not a joint trajectory"):
        fir_trajectory(1.0, trapezoidal_time_constants(1.0)).to_joint_trajectory()
