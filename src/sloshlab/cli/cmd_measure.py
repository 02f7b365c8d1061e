"""``sloshlab measure``: sloshing height from the two videos of an experiment folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register"]

_DESCRIPTION = """\
Measure the sloshing height eta(t) of the liquid peak from the two camera videos of one
experiment, without clicking.

EXPERIMENT_DIR holds the two videos (with audio), the two intrinsics files (OpenCV
FileStorage YAML: camera_matrix, distortion_coefficients, image_width, image_height,
optional model: fisheye) and a setup.yaml:

  marker: {dictionary: DICT_6X6_250, id: 0, size_m: 0.039}
  container: {radius_m: 0.049, fill_height_m: 0.078,
              bottom_center_in_marker_m: [x, y, z], axis_in_marker: [0, 1, 0]}
  cameras: {left:  {video: left.mp4,  intrinsics: left.yaml},
            right: {video: right.mp4, intrinsics: right.yaml}}

The first frames (rest_frames, default 20) must show the liquid at rest and the marker.
The videos are synchronised by their audio, each camera is located from the marker, the
liquid is segmented with thresholds calibrated on the rest frames, and the surface plane
is fitted to the liquid's upper edge back-projected onto the container wall.

Output CSV columns: t [s] (left video clock), eta [m], peak_x, peak_y, peak_z [m]
(container frame: origin at the bottom centre, z up the axis), confidence (0..1), flags.
"""


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``measure`` subcommand."""
    p = subparsers.add_parser(
        "measure",
        help="measure the sloshing height from two camera videos",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("experiment_dir", type=Path, metavar="EXPERIMENT_DIR")
    p.add_argument("-o", "--output", type=Path, required=True, help="output CSV file")
    p.add_argument(
        "--method", choices=("plane", "thesis"), default="plane",
        help="plane: wall back-projection + plane fit (default); thesis: triangulate the "
        "highest pixel of each camera (biased unless the cameras sit at the surface height)",
    )
    p.add_argument(
        "--thresholds", choices=("calibrated", "thesis"), default="calibrated",
        help="HSV thresholds: calibrated on the rest frames with lighting normalisation "
        "(default) or the lab's fixed ones, for comparison",
    )
    p.add_argument("--setup", default="setup.yaml", help="setup file name in the folder")
    p.add_argument("--plot", type=Path, default=None, help="also save a PNG plot of eta(t)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from sloshlab.vision.measure import measure_experiment

    def stage(s: str) -> None:
        print(f"[measure] {s}", file=sys.stderr)

    m = measure_experiment(
        args.experiment_dir, method=args.method, thresholds=args.thresholds,
        setup_name=args.setup, progress=not args.no_progress and sys.stderr.isatty(),
        on_stage=stage,
    )
    m.to_csv(args.output)
    if args.plot is not None:
        m.plot(args.plot)
    import numpy as np

    ok = np.isfinite(m.eta)
    print(
        f"wrote {args.output}: {m.t.size} samples, max eta {np.nanmax(m.eta) * 1e3:.2f} mm, "
        f"sync offset {m.sync_offset * 1e3:+.3f} ms (z-score {m.sync_zscore:.1f}), "
        f"rest level {m.rest_level * 1e3:.2f} mm, "
        f"{int((~ok).sum())} samples without a height, "
        f"marker reprojection {m.poses['left'].reprojection_error:.2f}/"
        f"{m.poses['right'].reprojection_error:.2f} px"
    )
    return 0
