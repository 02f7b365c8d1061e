"""The forward edge model end to end, on both synthetic generators, against the targets.

Issue 15's targets: eta RMS <= 0.3 mm and |peak bias| <= 2 % on every generator. Cases
still short of them are ``xfail(strict=True)`` with the measured figures; on generator 2
the model method (``shape="bessel2"``, its default) meets both since issue 15's
Session 6.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytestmark = [pytest.mark.vision, pytest.mark.slow]

RMS_TARGET = 0.3e-3
PEAK_TARGET = 0.02


def _scores(m: Any, truth: np.ndarray) -> tuple[float, float]:
    ok = np.isfinite(m.eta)
    assert ok.sum() >= m.eta.size - 8  # a few outlier frames at most
    rms = float(np.sqrt(np.mean((m.eta[ok] - truth[ok]) ** 2)))
    return rms, m.peak_eta() / float(truth.max()) - 1.0


@pytest.fixture(scope="module")
def model_gen1(experiment: Any) -> Any:
    from sloshlab.vision.measure import measure_experiment

    # generator 1 renders a plane surface and writes values proportional to light
    return measure_experiment(
        experiment.directory, method="model", shape="plane", transfer="linear"
    )


def test_model_height_rms_meets_the_target_on_generator_1(
    model_gen1: Any, experiment: Any
) -> None:
    rms, _ = _scores(model_gen1, experiment.eta(model_gen1.t))
    assert rms <= RMS_TARGET
    cal = model_gen1.info["edge_model"]
    assert 0.0 <= cal.depth <= 5e-3 and cal.n_frames > 10
    assert model_gen1.method == "model"


def test_model_peak_meets_the_target_on_generator_1(
    model_gen1: Any, experiment: Any
) -> None:
    # the level from the rest plane and a level per camera (issue 15, session 3): the
    # calibrated edge depth (3.7 mm) no longer moves the level; it read +4.6 % before
    _, bias = _scores(model_gen1, experiment.eta(model_gen1.t))
    assert abs(bias) <= PEAK_TARGET


def test_model_meets_the_targets_under_a_lighting_ramp(ramp_experiment: Any) -> None:
    from sloshlab.vision.measure import measure_experiment

    m = measure_experiment(
        ramp_experiment.directory, method="model", shape="plane", transfer="linear"
    )
    rms, bias = _scores(m, ramp_experiment.eta(m.t))
    assert rms <= RMS_TARGET
    assert abs(bias) <= PEAK_TARGET


@pytest.fixture(scope="module")
def gen2_measured(gen2_nominal: Any) -> tuple[Any, Any]:
    from sloshlab.vision.measure import measure_experiment

    d = gen2_nominal.directory
    return measure_experiment(d, method="model"), measure_experiment(d)


def test_model_beats_the_threshold_plane_on_generator_2(
    gen2_measured: tuple[Any, Any], gen2_nominal: Any
) -> None:
    model, plane = gen2_measured
    rms_model, _ = _scores(model, gen2_nominal.eta(model.t))
    rms_plane, _ = _scores(plane, gen2_nominal.eta(plane.t))
    assert rms_model < rms_plane


def test_model_meets_the_rms_target_on_generator_2(
    gen2_measured: tuple[Any, Any], gen2_nominal: Any
) -> None:
    # measured 0.253 mm (p90 0.39 mm, 2 frames flagged) with shape="bessel2": the
    # second mode is fitted in the 18 of 109 frames whose edge is the silhouette of the
    # surface inside the wall; the first mode alone read 0.34 mm (4 flagged)
    model, _ = gen2_measured
    rms, _ = _scores(model, gen2_nominal.eta(model.t))
    assert rms <= RMS_TARGET
    fit = model.info["plane"]
    assert fit.mode2 is not None and np.any(np.abs(fit.mode2).sum(axis=1) > 0)


def test_model_meets_the_peak_target_on_generator_2(
    gen2_measured: tuple[Any, Any], gen2_nominal: Any
) -> None:
    # -0.8 % on this take (shape="bessel2"); -1.6 % with the first mode alone
    model, _ = gen2_measured
    _, bias = _scores(model, gen2_nominal.eta(model.t))
    assert abs(bias) <= PEAK_TARGET
