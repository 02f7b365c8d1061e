"""The rest frames must show a still surface: a moving rest is refused, not measured."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sloshlab.errors import CalibrationError
from sloshlab.vision.measure import _check_rest_is_still

pytestmark = [pytest.mark.vision]


def _t(n: int) -> np.ndarray:
    return np.arange(n) * 1001 / 60000


def test_still_rest_with_noise_and_one_bad_frame_passes() -> None:
    rng = np.random.default_rng(0)
    eta = rng.normal(0.0, 0.1e-3, 20)
    eta[7] = 3e-3  # one misread frame is not a moving rest
    _check_rest_is_still(eta, np.full(20, 0.1e-3), _t(20))


def test_noisy_fit_widens_the_bound() -> None:
    # 1.5 mm scatter with a fit uncertainty of 0.5 mm: 4 sigma = 2 mm, still
    eta = np.tile([1.5e-3, -1.5e-3], 10)
    _check_rest_is_still(eta, np.full(20, 0.5e-3), _t(20))
    with pytest.raises(CalibrationError, match="not still"):
        _check_rest_is_still(eta, np.full(20, 0.1e-3), _t(20))


def test_drifting_rest_names_the_frames_and_the_motion() -> None:
    eta = np.linspace(-3e-3, 3e-3, 20)  # a drift of 6 mm over the rest frames
    eta[[3, 4]] = np.nan  # frames without a surface are not counted
    with pytest.raises(CalibrationError) as err:
        _check_rest_is_still(eta, np.full(20, 0.1e-3), _t(20))
    msg = str(err.value)
    assert "rest frames 0-19" in msg
    assert "up to 3.00 mm" in msg
    assert "+6.00 mm" in msg
    assert "rest_frames" in msg


@pytest.mark.slow
def test_normal_take_passes_the_guard(measured: Any) -> None:
    # the session fixture measured through the guard; its rest reads the fit's noise
    rest = measured.eta[:20]
    assert np.nanmax(np.abs(rest)) < 0.3e-3


@pytest.mark.slow
def test_take_moving_from_its_first_frame_is_refused(tmp_path: Path, rig: Any) -> None:
    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.synthetic import SurfaceMotion, write_synthetic_experiment

    # issue 15's cause 1: the motion starts at t = 0, so the rest frames (0.24-0.57 s
    # after the right camera's delay) see the wall height swing 1.1-2.3 mm
    ex = write_synthetic_experiment(
        tmp_path,
        rig=rig,
        duration=1.2,
        offset=0.2373,
        seed=1,
        motion=SurfaceMotion(t_start=0.0, amplitude=(0.05, 0.03)),
    )
    true_rest = ex.eta(ex.t_left[15:35])
    assert true_rest.min() > 1e-3  # the premise: every rest frame is off by > 1 mm
    with pytest.raises(CalibrationError, match=r"rest frames 0-19 .* not still"):
        measure_experiment(ex.directory)
