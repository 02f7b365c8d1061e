"""Benchmark: today's measurement on the second, independent generator (issue 15, item 2).

Renders each case with :func:`sloshlab.vision.synthetic2.render_experiment` (a ray-cast
Bessel-mode free surface, its own lighting, dye, lens, motion blur and H.264 at a
GoPro-like bitrate) and measures it with :func:`sloshlab.vision.measure.measure_experiment`
unchanged. Errors are against the generator's ground truth (the peak of the contact line
above rest) at the left frame times; frames the measurement sets to NaN (outliers) are
counted as flagged and left out of the error figures.

Targets (issue 15): eta RMS <= 0.3 mm and |peak bias| <= 2 % on every case, at 640x360
and 1080p. Run: ``python benchmarks/vision_generators.py [--cases nominal,h0.06]
[--keep DIR]``; it prints a Markdown table.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def _cases() -> dict[str, Callable[[Path], Any]]:
    from sloshlab.vision.synthetic2 import (
        BesselSloshing,
        CameraPlacement,
        Dye,
        Lighting,
        render_experiment,
    )

    yaw = math.radians(70.0)

    def at_height(h: float) -> Callable[[Path], Any]:
        return lambda d: render_experiment(
            d,
            left=CameraPlacement(height=h, azimuth=-yaw / 2),
            right=CameraPlacement(height=h, azimuth=yaw / 2),
        )

    return {
        "nominal 640x360": lambda d: render_experiment(d),
        "1080p": lambda d: render_experiment(d, resolution=(1920, 1080)),
        "cameras 0.06 m (below rest)": at_height(0.06),
        "cameras 0.10 m": at_height(0.10),
        "cameras 0.16 m": at_height(0.16),
        "cameras 0.20 m": at_height(0.20),
        "cameras 0.20 m, white table": lambda d: render_experiment(
            d,
            left=CameraPlacement(height=0.20, azimuth=-yaw / 2),
            right=CameraPlacement(height=0.20, azimuth=yaw / 2),
            lighting=Lighting(table_albedo=(0.8, 0.8, 0.8)),
        ),
        "planar, cameras 0.20 m (cross-check)": lambda d: render_experiment(
            d,
            left=CameraPlacement(height=0.20, azimuth=-yaw / 2),
            right=CameraPlacement(height=0.20, azimuth=yaw / 2),
            sloshing=BesselSloshing(planar=True),
        ),
        "lighting ramp": lambda d: render_experiment(
            d, lighting=Lighting(ramp_gain=0.65, ramp_temperature=3500.0)
        ),
        "dye x3": lambda d: render_experiment(d, dye=Dye().scaled(3.0)),
        "planar surface (cross-check)": lambda d: render_experiment(
            d, sloshing=BesselSloshing(planar=True)
        ),
        "small amplitude 3 mm": lambda d: render_experiment(
            d, sloshing=BesselSloshing(amplitude1=0.003, amplitude2=0.0004)
        ),
    }


def evaluate(exp: Any) -> dict[str, float]:
    """Measure an experiment folder and compare with its ground truth (mm, %)."""
    from sloshlab.vision.measure import measure_experiment

    t0 = time.perf_counter()
    m = measure_experiment(exp.directory)
    t_measure = time.perf_counter() - t0
    truth = exp.eta(m.t)
    ok = np.isfinite(m.eta)
    err = np.abs(m.eta[ok] - truth[ok])
    peak_true = float(truth.max())
    return {
        "rms_mm": float(np.sqrt(np.mean(err**2))) * 1e3,
        "p90_mm": float(np.percentile(err, 90)) * 1e3,
        "max_mm": float(err.max()) * 1e3,
        "peak_true_mm": peak_true * 1e3,
        "peak_bias_pct": 100.0 * (m.peak_eta() - peak_true) / peak_true,
        "flagged": float((~ok).sum()),
        "n": float(ok.size),
        "measure_s": t_measure,
        "outliers": m.outliers,  # type: ignore[dict-item]
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", default="", help="comma-separated case-name prefixes")
    ap.add_argument("--keep", type=Path, default=None, help="write the folders here")
    args = ap.parse_args()
    cases = _cases()
    want = [c for c in args.cases.split(",") if c]
    names = [n for n in cases if not want or any(n.startswith(w) for w in want)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep or Path(tmp)
        for i, name in enumerate(names):
            c0 = time.process_time()
            exp = cases[name](base / f"case{i}")
            c_render = time.process_time() - c0
            r = evaluate(exp)
            r["render_s"] = exp.render_seconds
            r["render_cpu_s"] = c_render
            rows.append((name, r))
            print(f"{name}: {r}", flush=True)
    print()
    print(
        "| case | eta RMS [mm] | p90 [mm] | max [mm] | true peak [mm] | peak bias "
        "| flagged / frames | render wall/CPU [s] | measure [s] |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in rows:
        print(
            f"| {name} | {r['rms_mm']:.2f} | {r['p90_mm']:.2f} | {r['max_mm']:.2f} "
            f"| {r['peak_true_mm']:.1f} | {r['peak_bias_pct']:+.1f} % "
            f"| {int(r['flagged'])} / {int(r['n'])} "
            f"| {r['render_s']:.0f} / {r['render_cpu_s']:.0f} "
            f"| {r['measure_s']:.0f} |"
        )


if __name__ == "__main__":
    main()
