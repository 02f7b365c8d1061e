"""Alignment: known shifts recovered, the thesis' peak method, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.analysis import (
    AlignmentError,
    Series,
    align,
    align_manual,
    align_peak,
    align_xcorr,
    correlation_at,
    read_series_csv,
    thesis_peak_window,
)
from sloshlab.errors import ConfigError
from tests.analysis.slosh_signals import camera_copy, oscillator_series

#: Required accuracy of the default alignment (issue 6) [s].
ATOL_SHIFT = 2e-3
#: Typical rest-phase detection noise of the 2024 measurements (median of the 18
#: series' first second, computed from measured/video_sloshing_2024) [m].
NOISE = 0.3e-3


def test_thesis_peak_window_hand_computed() -> None:
    # model peak at sample 1000 of 500 Hz -> t_M = 2 s -> 120 frames at 60 fps;
    # window length N_M / f_sM = 3000 / 500 = 6 s -> 360 frames.
    assert thesis_peak_window(600, 1000, 3000, 60.0, 500.0) == (480, 840)
    # the lab's manual offset Δ moves both ends
    assert thesis_peak_window(600, 1000, 3000, 60.0, 500.0, delta_frames=-5) == (
        475,
        835,
    )
    # 59.94 fps: 2 s = 119.88 frames -> rounds to 120; 6 s = 359.64 -> 360
    assert thesis_peak_window(600, 1000, 3000, 59.94, 500.0) == (480, 840)
    with pytest.raises(ConfigError, match="sampling rates"):
        thesis_peak_window(600, 1000, 3000, 0.0, 500.0)


def test_xcorr_recovers_known_shift_on_noisy_resampled_copy(
    rng: np.random.Generator,
) -> None:
    """Issue 6: <= 2 ms, while the thesis' peak alignment is off by far more."""
    model = oscillator_series(duration=1.0)
    err_x, err_p = [], []
    for k in range(30):
        shift = rng.uniform(2.0, 8.0)
        fps = 60.0 if k % 2 else 59.94  # the camera clock is either, and known here
        meas = camera_copy(model, shift, rng, fps=fps, noise=NOISE)
        ax = align_xcorr(meas, model)
        assert ax.stderr is not None
        # the reported confidence is consistent with the actual error
        assert abs(ax.shift - shift) <= 4 * ax.stderr + 1e-4
        assert ax.corr > 0.99
        err_x.append(ax.shift - shift)
        err_p.append(align_peak(meas, model).shift - shift)
    err_x, err_p = np.abs(err_x), np.abs(err_p)
    np.testing.assert_array_less(err_x, ATOL_SHIFT)
    # the comparison the issue asks to show: peak alignment jumps between the nearly
    # equal crests of |eta| (half a sloshing period = 164 ms apart) on such data
    assert err_p.max() > 0.1
    assert err_p.max() > 50 * err_x.max()


def test_xcorr_on_real_measurement(matrix_dir, rng: np.random.Generator) -> None:
    """A 500 Hz 'model' cut from a real measured series is put back where it was."""
    meas = read_series_csv(
        matrix_dir / "measured/video_sloshing_2024/TRD_2D_0.3m_2.2s_270deg_eta.csv"
    ).magnitude()
    t_model = np.arange(0.0, 8.0, 0.002)
    for _ in range(5):
        shift = rng.uniform(3.0, 12.0)
        model = Series(t_model, np.interp(t_model + shift, meas.t, meas.eta), "copy")
        al = align_xcorr(meas, model)
        assert abs(al.shift - shift) < 1e-3
        assert not al.ambiguous


def test_peak_alignment_of_single_peak() -> None:
    t_model = np.arange(0.0, 4.0, 0.002)
    model = Series(t_model, np.exp(-(((t_model - 1.5) / 0.2) ** 2)), "bump")
    t = np.arange(0.0, 10.0, 1 / 60)
    meas = Series(t, np.exp(-(((t - 1.5 - 3.0) / 0.2) ** 2)), "measured")
    al = align_peak(meas, model)
    assert abs(al.shift - 3.0) <= 0.5 / 60  # rounded to a whole frame, as in the thesis
    assert al.method == "peak" and al.stderr is None
    # the same as the fixed eq. 4.7-4.8 on the sample indices
    k0, _ = thesis_peak_window(
        int(np.argmax(meas.eta)),
        int(np.argmax(model.eta)),
        model.t.size,
        1 / meas.dt,
        1 / model.dt,
    )
    assert al.shift == pytest.approx(k0 * meas.dt, abs=1e-9)
    shifted = align_peak(meas, model, delta_frames=2)
    assert shifted.shift == pytest.approx(al.shift + 2 / 60, abs=1e-9)


def test_shift_bounds_and_runner_up(
    model_series: Series, rng: np.random.Generator
) -> None:
    meas = camera_copy(model_series, 4.0, rng, noise=NOISE)
    best = align_xcorr(meas, model_series)
    assert best.runner_up is not None and best.runner_up_corr is not None
    assert best.runner_up_corr < best.corr
    # forbidding the true lobe gives a worse, different shift
    other = align_xcorr(meas, model_series, shift_bounds=(4.1, 6.0))
    assert 4.1 <= other.shift <= 6.0
    assert other.corr < best.corr


def test_manual_and_dispatch(model_series: Series, rng: np.random.Generator) -> None:
    meas = camera_copy(model_series, 4.0, rng, noise=NOISE)
    man = align(meas, model_series, method="manual", shift=4.0)
    assert man.shift == 4.0 and man.method == "manual"
    assert man.corr == pytest.approx(correlation_at(meas, model_series, 4.0)[0])
    assert align(meas, model_series, method="peak").method == "peak"
    with pytest.raises(ConfigError, match="unknown alignment method"):
        align(meas, model_series, method="dtw")
    with pytest.raises(ConfigError, match="needs a shift"):
        align(meas, model_series, method="manual")
    with pytest.raises(ConfigError, match="use method='manual'"):
        align(meas, model_series, shift=1.0)
    with pytest.raises(ConfigError, match="not for xcorr"):
        align(meas, model_series, delta_frames=3)
    with pytest.raises(ConfigError, match="finite"):
        align_manual(meas, model_series, float("nan"))


def test_no_overlap_is_a_clear_error(
    model_series: Series, rng: np.random.Generator
) -> None:
    meas = camera_copy(model_series, 4.0, rng, noise=NOISE)
    with pytest.raises(AlignmentError, match="do not overlap"):
        align_manual(meas, model_series, 100.0)
    with pytest.raises(AlignmentError, match="no admissible shift"):
        align_xcorr(meas, model_series, shift_bounds=(50.0, 60.0))
    # scoring a shift that leaves the model outside the measurement is refused too
    from sloshlab.analysis.metrics import score

    with pytest.raises(AlignmentError, match="do not overlap"):
        score(meas, model_series, -50.0)


def test_flat_and_irregular_series_are_refused(model_series: Series) -> None:
    t = np.arange(0.0, 10.0, 1 / 60)
    flat = Series(t, np.zeros_like(t), "flat")
    with pytest.raises(AlignmentError, match="flat is constant"):
        align_xcorr(flat, model_series)
    gappy_t = np.delete(t, np.arange(100, 110))  # 10 missing frames
    gappy = Series(gappy_t, np.sin(gappy_t), "gappy")
    with pytest.raises(AlignmentError, match="not regular"):
        align_xcorr(gappy, model_series)
    with pytest.raises(ConfigError, match="min_overlap"):
        align_xcorr(Series(t, np.sin(t)), model_series, min_overlap=0.0)
