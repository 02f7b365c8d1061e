"""Free-decay identification of omega and zeta (synthetic and the lab's F/T bag)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from sloshlab.errors import ShapeError
from sloshlab.sloshing import identify_decay


def test_recovers_synthetic_damped_sine(rng: np.random.Generator) -> None:
    t = np.arange(0.0, 8.0, 0.002)
    w, z = 19.1, 0.007
    wd = w * math.sqrt(1 - z * z)
    y = 0.4 * np.exp(-z * w * t) * np.cos(wd * t + 0.3) + 0.01
    y += 0.005 * rng.standard_normal(t.size)
    fit = identify_decay(t, y)
    assert fit.omega == pytest.approx(w, rel=1e-3)
    assert fit.zeta == pytest.approx(z, rel=0.03)
    assert fit.decay_rate == pytest.approx(z * w, rel=0.03)


def test_lab_force_torque_free_decay(matrix_dir: Path) -> None:
    path = matrix_dir / "measured/ft_and_joint_bags/290425_y_noRot_ft.csv"
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(r["t_rel_s"]) for r in rows])
    fy = np.array([float(r["Fy_N"]) for r in rows])
    # motion ends at ~2.25 s; the free decay follows
    fit = identify_decay(t, fy, t_start=3.0)
    # INDEX.md: free decay ~3.03 Hz, zeta ~0.0067; theory 19.149 rad/s, 0.0051
    assert fit.omega / (2 * math.pi) == pytest.approx(3.03, abs=0.01)
    assert 0.006 < fit.zeta < 0.0075


def test_too_short_window_raises() -> None:
    t = np.arange(0.0, 0.5, 0.002)
    with pytest.raises(ShapeError, match="fewer than 3 periods"):
        identify_decay(t, np.cos(19 * t))
    with pytest.raises(ShapeError, match="same shape"):
        identify_decay(t, np.cos(19 * t)[:-1])
