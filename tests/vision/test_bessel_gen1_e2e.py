"""Generator 1 with the first Bessel mode: the model method meets the targets, the plane not.

Issue 15's targets: eta RMS <= 0.3 mm and |peak bias| <= 2 %. Generator 1 renders a
plane unless asked (``SurfaceMotion(shape="bessel")``); a real liquid's first mode is flat
across the wall, which is what misleads the threshold plane on generator 2. This take
(2 s, 640x360, seed 1, cameras 45 mm above rest) shows it on generator 1 too. Cases still
short of the targets are ``xfail(strict=True)`` with the measured figures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytestmark = [pytest.mark.vision, pytest.mark.slow]

RMS_TARGET = 0.3e-3
PEAK_TARGET = 0.02


@pytest.fixture(scope="module")
def bessel_take(tmp_path_factory: pytest.TempPathFactory) -> Any:
    from sloshlab.vision.synthetic import SurfaceMotion, write_synthetic_experiment

    out: Path = tmp_path_factory.mktemp("gen1_bessel")
    return write_synthetic_experiment(
        out,
        duration=2.0,
        motion=SurfaceMotion(t_start=0.6, shape="bessel"),
        seed=1,
    )


def _scores(m: Any, truth: np.ndarray) -> tuple[float, float]:
    ok = np.isfinite(m.eta)
    assert ok.sum() >= m.eta.size - 8  # a few outlier frames at most
    rms = float(np.sqrt(np.mean((m.eta[ok] - truth[ok]) ** 2)))
    return rms, m.peak_eta() / float(truth.max()) - 1.0


def test_model_method_meets_both_targets_on_a_bessel_surface(bessel_take: Any) -> None:
    from sloshlab.vision.measure import measure_experiment

    # generator 1 writes values proportional to light; the fitted shape is the mode's
    m = measure_experiment(
        bessel_take.directory, method="model", shape="bessel", transfer="linear"
    )
    rms, bias = _scores(m, bessel_take.eta(m.t))
    # measured: 0.147 mm, -0.1 % (the calibrated edge depth 0.45 mm)
    assert rms <= RMS_TARGET
    assert abs(bias) <= PEAK_TARGET


@pytest.mark.xfail(
    strict=True,
    reason="measured on this take: the threshold plane reads the Bessel surface's peak "
    "+3.4 % high (eta RMS 0.330 mm); on the same motion as a plane it read +0.2 % "
    "(2.5-s take). Its edge sits nearer the contact line at the crest, where the "
    "surface is flat across the wall (issue 15, Session 3b)",
)
def test_plane_method_meets_the_peak_target_on_a_bessel_surface(
    bessel_take: Any,
) -> None:
    from sloshlab.vision.measure import measure_experiment

    m = measure_experiment(bessel_take.directory)
    _, bias = _scores(m, bessel_take.eta(m.t))
    assert abs(bias) <= PEAK_TARGET


def test_measure_cli_ray_mean_rule_meets_both_targets(
    bessel_take: Any, tmp_path: Path
) -> None:
    import csv

    from sloshlab.cli.main import main

    out = tmp_path / "ray_mean.csv"
    args = ["measure", str(bessel_take.directory), "-o", str(out), "--no-progress"]
    args += ["--method", "model", "--transfer", "linear", "--edge-rule", "ray_mean"]
    assert main(args) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    eta = np.array([float(r["eta"]) for r in rows])
    ok = np.isfinite(eta)
    truth = bessel_take.eta(t)
    # measured: 0.169 mm, +0.7 % (the calibrated edge depth 0)
    assert np.sqrt(np.mean((eta[ok] - truth[ok]) ** 2)) <= RMS_TARGET
    assert abs(np.nanmax(eta) / truth.max() - 1.0) <= PEAK_TARGET
