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

Output CSV columns: t [s] (left video clock), eta [m], eta_u [m] (standard uncertainty:
plane-fit covariance, half the two cameras' disagreement, marker reprojection error),
peak_x, peak_y, peak_z [m] (container frame: origin at the bottom centre, z up the
axis), confidence (0..1), flags. Frames that fail the outlier tests (flags spike: a
jump the liquid cannot make between frames at its first-mode frequency;
cameras_disagree: the two cameras' estimates differ beyond their scatter) have eta,
eta_u and the peak empty (nan), so a series' peak never comes from them.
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
        "--method",
        choices=("model", "plane", "thesis"),
        default="plane",
        help="model: sub-pixel edge from the colour profile and a forward model of the "
        "edge ray's path in the liquid, its depth calibrated so the two cameras agree; "
        "plane: the 30%% saturation edge back-projected onto the wall + plane fit "
        "(default); thesis: triangulate the highest pixel of each camera (biased unless "
        "the cameras sit at the surface height)",
    )
    p.add_argument(
        "--shape",
        choices=("bessel2", "bessel", "plane"),
        default="bessel2",
        help="--method model: surface shape between the wall points: bessel2 (default), "
        "the first antisymmetric sloshing mode and, in the frames whose edge it does "
        "not explain, the second (its surface can rise above the contact line inside "
        "the wall), with the ray_mean rule; bessel, the first mode alone; or a plane",
    )
    p.add_argument(
        "--transfer",
        choices=("srgb", "linear"),
        default="srgb",
        help="--method model: how the videos encode light: srgb (cameras; default) or "
        "linear (values proportional to light, like sloshlab's first synthetic renderer)",
    )
    p.add_argument(
        "--edge-depth-mm",
        type=float,
        default=None,
        help="--method model: the edge ray's path in the liquid [mm]; default: "
        "calibrated on the video (the depth at which the two cameras agree best)",
    )
    p.add_argument(
        "--edge-rule",
        choices=("point", "ray_mean"),
        default="point",
        help="--method model, --shape bessel: fit the surface through the point at the "
        "edge depth along each edge ray (default), or make its mean height along the "
        "ray's exponential path equal the ray's, from the ray's silhouette (ray_mean)",
    )
    p.add_argument(
        "--thresholds",
        choices=("calibrated", "thesis"),
        default="calibrated",
        help="HSV thresholds: calibrated on the rest frames with lighting normalisation "
        "(default) or the lab's fixed ones, for comparison",
    )
    p.add_argument(
        "--setup", default="setup.yaml", help="setup file name in the folder"
    )
    p.add_argument(
        "--plot", type=Path, default=None, help="also save a PNG plot of eta(t)"
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument(
        "--debug",
        type=Path,
        default=None,
        metavar="DIR",
        help="also write per-frame overlays (edge points, fitted surface, peak) of the "
        "worst and of evenly spaced frames, and contact_sheet.png of the worst, to DIR",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from sloshlab.vision.measure import measure_experiment

    def stage(s: str) -> None:
        print(f"[measure] {s}", file=sys.stderr)

    m = measure_experiment(
        args.experiment_dir,
        method=args.method,
        thresholds=args.thresholds,
        shape=args.shape,
        transfer=args.transfer,
        edge_depth=None if args.edge_depth_mm is None else args.edge_depth_mm * 1e-3,
        edge_rule=args.edge_rule,
        setup_name=args.setup,
        progress=not args.no_progress and sys.stderr.isatty(),
        on_stage=stage,
    )
    m.to_csv(args.output)
    if args.plot is not None:
        m.plot(args.plot)
    import numpy as np

    ok = np.isfinite(m.eta)
    k_peak = int(np.nanargmax(np.where(ok, m.eta, -np.inf)))
    out = m.outliers
    print(
        f"wrote {args.output}: {m.t.size} samples, max eta {m.peak_eta() * 1e3:.2f} ± "
        f"{m.eta_u[k_peak] * 1e3:.2f} mm (unflagged frames), median eta_u "
        f"{np.nanmedian(m.eta_u) * 1e3:.2f} mm, "
        f"sync offset {m.sync_offset * 1e3:+.3f} ms (z-score {m.sync_zscore:.1f}), "
        f"rest level {m.rest_level * 1e3:.2f} mm, "
        f"{int((~ok).sum())} samples without a height "
        f"({out['spike']} spike, {out['cameras_disagree']} cameras_disagree outliers), "
        f"marker reprojection {m.poses['left'].reprojection_error:.2f}/"
        f"{m.poses['right'].reprojection_error:.2f} px"
    )
    if args.debug is not None:
        from sloshlab.vision.debug import write_debug

        files = write_debug(m, args.debug)
        print(f"debug: {len(files.frames)} overlays and {files.contact_sheet}")
    return 0
