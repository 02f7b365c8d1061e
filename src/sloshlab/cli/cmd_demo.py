"""``sloshlab demo``: the main job on the embedded default."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``demo`` subcommand."""
    p = sub.add_parser(
        "demo",
        help="run the main job on the embedded default data",
        description=(
            "Run the main job on the embedded default: the thesis' Chapter-4 test motions "
            "(vendored lab files) solved on the Smart SiX from their start configurations, "
            "checked (continuity, limits, joint speeds with safety factor 2), written as "
            "joint CSVs, with a summary table."
        ),
    )
    p.add_argument(
        "-o",
        "--output",
        default="demo-output",
        help="output folder (default: demo-output)",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from sloshlab.experiment import run_demo

    t0 = time.perf_counter()
    results = run_demo(args.output)
    print(
        "sloshlab demo: robot-side planning check of the thesis Chapter-4 test motions "
        "on the Comau Smart SiX (tool: container TCP 80 mm along flange z)"
    )
    print(
        f"{'motion':<52} {'family':<13} {'dur[s]':>6} {'status':>6} {'v/(vmax/2)':>10}  worst offender"
    )
    for r in results:
        if r.report is not None:
            ratio = float(np.max(r.report.max_speed / r.report.speed_limit))
            worst = r.report.failures[0] if r.report.failures else "-"
        else:
            ratio, worst = float("nan"), r.error
        print(
            f"{r.name:<52} {r.family:<13} {r.duration:6.2f} {r.status:>6} {ratio:10.2f}  {worst[:90]}"
        )
    n_pass = sum(r.status == "PASS" for r in results)
    print(
        f"{n_pass}/{len(results)} motions pass every check; joint CSVs and summary.csv in "
        f"{args.output}/ ({time.perf_counter() - t0:.1f} s)"
    )
    print(
        "Not part of this demo yet: sloshing prediction, simulated execution, camera "
        "rendering and measurement."
    )
    return 0
