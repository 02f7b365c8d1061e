"""Benchmarks of sloshlab.analysis (issue 6): alignment accuracy and speed.

Run: ``.venv/bin/python benchmarks/analysis.py [path/to/shared/data/matrix]``

1. Accuracy of the default alignment (xcorr + least squares) against the thesis' peak
   alignment on sloshing-like series: a 500 Hz model, and a 60/59.94 fps noisy copy at a
   known random shift (noise 0.3 and 0.5 mm, the range of the lab's rest-phase noise).
2. Time of one alignment (a 20 s camera series against a 7 s model).
3. Time of ``validate`` on the real data set (18 motions x every model), with figures.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "analysis"))
from slosh_signals import camera_copy, oscillator_series  # noqa: E402

from sloshlab.analysis import align_peak, align_xcorr  # noqa: E402


def accuracy(n_trials: int = 100) -> None:
    model = oscillator_series(duration=1.0)
    print(f"alignment error over {n_trials} seeded trials (|shift error|, ms)")
    print("noise_mm  xcorr_max  xcorr_rms  peak_median  peak_p90  peak_max")
    for noise in (0.3e-3, 0.5e-3):
        rng = np.random.default_rng(20261214)
        ex, ep = [], []
        for k in range(n_trials):
            shift = rng.uniform(2.0, 8.0)
            meas = camera_copy(
                model, shift, rng, fps=60.0 if k % 2 else 59.94, noise=noise
            )
            ex.append(align_xcorr(meas, model).shift - shift)
            ep.append(align_peak(meas, model).shift - shift)
        ex_a, ep_a = np.abs(ex) * 1e3, np.abs(ep) * 1e3
        print(
            f"{noise * 1e3:8.1f}  {ex_a.max():9.3f}  {np.sqrt(np.mean(ex_a**2)):9.3f}  "
            f"{np.median(ep_a):11.1f}  {np.percentile(ep_a, 90):8.1f}  {ep_a.max():8.1f}"
        )


def speed() -> None:
    model = oscillator_series(duration=1.0)
    meas = camera_copy(model, 5.0, np.random.default_rng(1), noise=0.3e-3)
    align_xcorr(meas, model)  # warm-up (scipy import)
    n = 50
    t0 = time.perf_counter()
    for _ in range(n):
        align_xcorr(meas, model)
    dt = (time.perf_counter() - t0) / n
    print(
        f"align_xcorr: {dt * 1e3:.1f} ms per pair ({meas.t.size} camera samples, "
        f"{model.t.size} model samples)"
    )


def validate_dataset(matrix: Path) -> None:
    from sloshlab.cli.main import main

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        rc = main(["validate", str(matrix), "-o", tmp, "--no-progress"])
        print(
            f"sloshlab validate (all motions, all models, figures): "
            f"{time.perf_counter() - t0:.1f} s, exit {rc}"
        )


if __name__ == "__main__":
    accuracy()
    speed()
    default = Path(__file__).resolve().parents[2] / "shared" / "data" / "matrix"
    matrix = Path(sys.argv[1]) if len(sys.argv) > 1 else default
    if matrix.is_dir():
        validate_dataset(matrix)
    else:
        print(f"skipping validate: no data set at {matrix}")
