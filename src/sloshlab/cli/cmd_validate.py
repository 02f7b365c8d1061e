"""``sloshlab validate``: predict, align and score every model on a data set."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sloshlab.cli._common import add_dataset_container_arguments

__all__ = ["register"]

_DESCRIPTION = """\
For every measured sloshing height in DATASET that has a matching end-effector motion
(measured/<campaign>/<name>_eta.csv with motions/<campaign>/ee/<name>.csv, as in the
lab's MATRIX extract), predict every sloshing model, align each prediction with the
measurement, compute the thesis errors (E%%, E_mm), RMSE, residual errors and sigma_R,
and write a report folder: summary.csv (model,shift_s,E_pct,E_mm,rmse_mm,motion,family),
metrics.csv, figures/<motion>.png (SMD and pendulum panels, measurement in both),
report.md and report.html, with tables per trajectory family as in thesis §4.4.3.

The model runs from the CSV start (1 s of rest) to the motion end plus one motion
duration Te; the scored window is the lab's 1.5 Te from the motion start, the residual
phase is after the motion end. Heights are compared as |eta|.

Exit status: 0 if every model was compared on every motion, 3 if some pairs failed
(they are listed in the report), 1 on an error.

Example:
  sloshlab validate ../shared/data/matrix -o report/
  sloshlab validate ../shared/data/matrix -o report/ --motions 'TRD_*' --models L2 NL2
"""


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``validate`` subcommand."""
    p = subparsers.add_parser(
        "validate",
        help="predict every model for every measured motion of a data set and report",
        description=_DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("dataset", type=Path, metavar="DATASET", help="data-set folder")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=Path,
        metavar="DIR",
        help="report folder (created)",
    )
    p.add_argument(
        "--models",
        nargs="+",
        metavar="NAME",
        help="models to run (default: every model of sloshlab.sloshing)",
    )
    p.add_argument(
        "--motions",
        nargs="+",
        default=[],
        metavar="PATTERN",
        help="shell patterns on motion names, e.g. 'RD_*' (default: all)",
    )
    p.add_argument(
        "--method",
        choices=("xcorr", "peak"),
        default="xcorr",
        help="alignment method (default xcorr)",
    )
    p.add_argument(
        "--align-on",
        metavar="MODEL",
        help="align this model and use its shift for all models of a motion",
    )
    add_dataset_container_arguments(p, radius=0.049, fill_height=0.08)
    p.add_argument(
        "--fps",
        type=float,
        metavar="HZ",
        help="camera frame rate [Hz] (default: the files' 60 fps clock)",
    )
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from sloshlab.cli._common import check_container

    check_container(args.radius, args.fill_height)
    from sloshlab.analysis.report import write_report
    from sloshlab.campaign.validation import validate

    result = validate(
        args.dataset,
        models=args.models,
        patterns=args.motions,
        radius=args.radius,
        fill_height=args.fill_height,
        method=args.method,
        align_on=args.align_on,
        fps=args.fps,
        progress=not args.no_progress,
    )
    notes = [
        f"data set: {args.dataset}",
        f"models: {', '.join(result.models)}",
        f"motions: {len(result.comparisons)} compared"
        + (f" (patterns {' '.join(args.motions)})" if args.motions else ""),
        f"container: R = {args.radius} m, h = {args.fill_height} m",
        f"alignment: {args.method}"
        + (f" on {args.align_on}" if args.align_on else " per model"),
        "heights compared as |η|; window 1.5 Te from the motion start",
        f"time: motions {result.timings.get('motion_s', 0):.1f} s, "
        f"predict {result.timings.get('predict_s', 0):.1f} s, "
        f"compare {result.timings.get('compare_s', 0):.1f} s",
    ]
    files = write_report(
        result.comparisons,
        args.output,
        title="sloshlab validation report",
        notes=notes,
        failures=result.failures,
        figures=not args.no_figures,
    )
    n_ok = sum(len(c.results) for c in result.comparisons)
    print(
        f"compared {n_ok} model/motion pairs over {len(result.comparisons)} motions; "
        f"{len(result.failures)} failed"
    )
    if len(result.comparisons) > 1 and n_ok:
        from sloshlab.analysis.families import family_table, format_family_table
        from sloshlab.analysis.report import family_error_rows

        header, *body = format_family_table(
            family_table(family_error_rows(result.comparisons))
        )
        print("|E%| per family: median / mean / max (signed mean)")
        widths = [max(len(r[j]) for r in (header, *body)) for j in range(len(header))]
        for r in (header, *body):
            print(
                "  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)).rstrip()
            )
        if files.families is not None:
            print(f"per-family table: {files.families}")
    for motion, model, why in result.failures:
        print(f"  failed: {motion} / {model}: {why}", file=sys.stderr)
    print(f"report: {files.html}")
    return 3 if result.failures else 0
