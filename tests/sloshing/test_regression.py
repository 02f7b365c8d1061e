"""Regression against the lab's 2024 measurements (LE/RD/TRD, 18 video series).

Peak error E% = 100 (max eta_model - max |eta_exp|) / max |eta_exp| (thesis eq. 4.9).
Peaks need no time alignment. Parameters come from theory (Container defaults) or from
the force/torque free decay identified once (test_identify.py); nothing is fitted per
motion.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from sloshlab.sloshing import Container, motion_from_ee_csv, predict, predict_batch

# Reference §8.5 (an independent Python port on analytic inputs, solve_ivp, R 49 mm,
# h 80 mm): motion -> (L2, L1, NL2 alpha=0.58, 3-mode linear) [mm]
PORT = {
    "RD_2D_0.3m_6.3s_720deg": (24.78, 25.75, 20.14, 23.43),
    "RD_3D_0.3m_6.3s_720deg": (37.23, 38.20, 28.37, 34.82),
    "TRD_2D_0.3m_2.2s_270deg": (33.54, 34.66, 26.49, 31.23),
    "TRD_3D_0.3m_2.8s_270deg": (25.83, 26.50, 20.92, 24.14),
    "LE_2D_0m_5s_900deg": (35.01, 37.30, 28.36, 32.96),
    "LE_3D_0m_5s_900deg": (40.03, 42.12, 30.47, 36.57),
}


def _names(matrix_dir: Path) -> list[str]:
    files = sorted((matrix_dir / "measured/video_sloshing_2024").glob("*_eta.csv"))
    return [f.name[: -len("_eta.csv")] for f in files]


def _measured_peak(matrix_dir: Path, name: str) -> float:
    path = matrix_dir / "measured/video_sloshing_2024" / f"{name}_eta.csv"
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    return max(abs(float(r["eta_mm"])) for r in rows) / 1000.0


def _te(name: str) -> float:
    return float(name.split("_")[3].rstrip("s"))


@pytest.fixture(scope="module")
def lab_motions(matrix_dir: Path) -> dict[str, object]:
    out = {}
    for name in _names(matrix_dir):
        out[name] = motion_from_ee_csv(
            matrix_dir / "motions/validation_2024/ee" / f"{name}.csv"
        )
    return out


@pytest.mark.slow
def test_against_independent_port(lab_motions: dict[str, object]) -> None:
    c = Container()
    for name, ref in PORT.items():
        m = lab_motions[name]
        got = [
            predict(m, c, model, extend=_te(name) + 1.0).peak * 1000
            for model in ("L2", "L1", "NL2")
        ]
        got.append(
            predict(m, c, "multimode", n_modes=3, extend=_te(name) + 1.0).peak * 1000
        )
        # the port used analytic inputs and RK45; we differentiate the EE file
        np.testing.assert_allclose(got, ref, rtol=5e-3, err_msg=name)


@pytest.mark.slow
def test_accuracy_target_le_rd_trd(
    matrix_dir: Path, lab_motions: dict[str, object]
) -> None:
    names = _names(matrix_dir)
    assert len(names) == 18
    containers = {
        "theory": Container(),
        "F/T decay": Container(omega=19.049, zeta=0.00666),
    }
    medians = {}
    for label, c in containers.items():
        for model in ("L2", "NL1", "NL2", "P2", "multimode"):
            errs = []
            for name in names:
                peak = predict(lab_motions[name], c, model, extend=_te(name) + 1.0).peak
                exp = _measured_peak(matrix_dir, name)
                errs.append(100.0 * (peak - exp) / exp)
            medians[(label, model)] = float(np.median(np.abs(errs)))
    best = min(medians.values())
    # issue target: the best model's median |E%| <= 10 % on LE/RD/TRD
    assert best <= 10.0, medians
    # the nonlinear SMD is the best family here with theory parameters
    assert medians[("theory", "NL2")] <= 10.0


def test_batch_equals_single(lab_motions: dict[str, object]) -> None:
    names = ["TRD_2D_0.3m_2.2s_270deg", "TRD_2D_0.3m_2.4s_270deg"]
    ms = [lab_motions[n] for n in names]
    # different lengths: one call per grid; different containers broadcast
    cs = [Container(), Container(0.05, 0.08)]
    batch = predict_batch(ms, cs, "NL2")
    for m, c, r in zip(ms, cs, batch, strict=True):
        single = predict(m, c, "NL2")
        np.testing.assert_allclose(r.eta, single.eta, rtol=0, atol=1e-15)
    # one motion, many parameter sets on one grid (compiled parallel loop)
    sweep = [Container(zeta=z) for z in np.linspace(0.004, 0.02, 9)]
    res = predict_batch(ms[0], sweep, "L2")
    peaks = [r.peak for r in res]
    assert peaks == sorted(peaks, reverse=True)  # more damping, lower peak
    np.testing.assert_allclose(
        res[0].eta, predict(ms[0], sweep[0], "L2").eta, atol=1e-15
    )
