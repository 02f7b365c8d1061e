"""Speed of one anti-sloshing optimisation on the lab's 2025 arc problem (issue 13).

The path is the forward kinematics of the lab's joint file
``motions/multicontainer_2025/TO_arc_0.015eta_lim_4containers_180_deg.csv``, the tray is
the lab's 4-container tray (R = 35 mm, h = 49 mm, 115 mm from the centre, tool 0.106 m),
eta_lim = 15 mm, model NL2 with multimode as check model (the defaults of
``sloshlab optimize``). Target: one arc optimisation <= 30 s on a 2-core machine. Prints
wall and CPU time and the ratio to one batched evaluation of 8 candidate motions (the
unit of work of the duration scan), measured in the same process.

Needs the lab data (``SLOSHLAB_SHARED`` or ../shared). Run:
``python benchmarks/optimize.py [--quick] [--shape ocp --ocp-knots N --ocp-iterations K]``
(``--quick``: the thesis law shape only; ``--shape ocp``: the optimal-control law of
:mod:`sloshlab.design.ocp`, also printing the rigid-body bound and a CPU profile).

The tilt case (issue 13, Session 3): ``--shape spline --tilt 0.5 --tilt-smoothing-s
0.04 --check-model P6D`` (multimode optimised, P6D in the constraint; the smooth law of
:mod:`sloshlab.design.spline`, the tilt of :mod:`sloshlab.design.tilt`).

The free orientation (issue 13, Session 4): ``--shape ocp --orientation free
--orientation-pivot tcp`` (multimode optimised; :mod:`sloshlab.design.orientation`).
The multimode and P6D peaks of the optimum are printed re-predicted from its joints.

Multiple shooting with IPOPT (issue 13, Session 5): ``--shape ocp --ocp-solver ipopt
--orientation free --orientation-pivot tcp --margin-mm 1.0``
(:mod:`sloshlab.design.shooting`; the ``design`` extra), also printing IPOPT's rounds.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time

import numpy as np
from _lab_arc import ARC, lab_arc

from sloshlab.design import (
    DesignOptions,
    evaluate_candidates,
    optimize_motion,
)
from sloshlab.design.optimize import Candidate
from sloshlab.design.report import reference_peaks
from sloshlab.sloshing.tray import predict_trays, tray_motions_batch


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--shape", default="optimise")
    ap.add_argument("--ocp-knots", type=int, default=20)
    ap.add_argument("--ocp-iterations", type=int, default=250)
    ap.add_argument("--ocp-warm-fir", action="store_true")
    ap.add_argument(
        "--ocp-solver", default="cobyla", choices=["cobyla", "slsqp", "ipopt"]
    )
    ap.add_argument("--ocp-intervals", type=int, default=60)
    ap.add_argument("--margin-mm", type=float, default=None)
    ap.add_argument("--restarts", type=int, default=1, help="COBYLA restarts (1)")
    ap.add_argument(
        "--tilt-knots", type=int, default=0, help="k(s) coefficients (0: constant)"
    )
    ap.add_argument("--profile", action="store_true", help="print a cProfile summary")
    ap.add_argument(
        "--tilt",
        type=float,
        default=None,
        help="tilt compensation factor in [0, 1] (default: no tilt)",
    )
    ap.add_argument("--tilt-smoothing-s", type=float, default=0.05)
    ap.add_argument("--orientation", default="path", choices=["path", "free"])
    ap.add_argument("--orientation-knots", type=int, default=4)
    ap.add_argument("--orientation-pivot", default="pendulum")
    ap.add_argument("--model", default=None, help="default: NL2, multimode with --tilt")
    ap.add_argument(
        "--check-model",
        action="append",
        default=None,
        help="repeatable; default: multimode without --tilt, none with it",
    )
    args = ap.parse_args()
    arc = lab_arc()
    robot, tray, jt, path = arc.robot, arc.tray, arc.joints, arc.path
    turned = args.tilt is not None or args.orientation == "free"
    opts = DesignOptions(
        shape="trapezoidal" if args.quick else args.shape,
        ocp_knots=args.ocp_knots,
        ocp_iterations=args.ocp_iterations,
        ocp_warm_fir=args.ocp_warm_fir,
        ocp_solver=args.ocp_solver,
        ocp_intervals=args.ocp_intervals,
        ocp_restarts=args.restarts,
        tilt_knots=args.tilt_knots,
        tilt=args.tilt,
        tilt_smoothing=args.tilt_smoothing_s,
        model=args.model or ("multimode" if turned else "NL2"),
        check_models=tuple(
            args.check_model
            if args.check_model is not None
            else (() if turned else ("multimode",))
        ),
        orientation=args.orientation,
        orientation_knots=args.orientation_knots,
        orientation_pivot=args.orientation_pivot,
        **({} if args.margin_mm is None else {"margin": args.margin_mm * 1e-3}),
    )
    # warm-up (numba compilation) and the unit of work
    cands = [Candidate((1.0 + 0.05 * k, 0.5, 0.5)) for k in range(8)]
    evaluate_candidates(path, tray, cands, opts)
    t0, c0 = time.perf_counter(), time.process_time()
    evaluate_candidates(path, tray, cands, opts)
    unit_wall, unit_cpu = time.perf_counter() - t0, time.process_time() - c0
    prof = cProfile.Profile() if args.profile else None
    t0, c0 = time.perf_counter(), time.process_time()
    if prof is not None:
        prof.enable()
    res = optimize_motion(path, tray, opts)
    if prof is not None:
        prof.disable()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    lab = reference_peaks(robot, jt, tray, opts, name=ARC.name)
    print(f"load average: {os.getloadavg()[0]:.2f}")
    print(
        f"one batched evaluation of 8 candidates: {unit_wall:.3f} s wall, {unit_cpu:.3f} s CPU"
    )
    print(
        f"arc optimisation ({opts.shape}): {wall:.1f} s wall, {cpu:.1f} s CPU, "
        f"{res.n_evaluations} candidate evaluations; ratio to the unit: "
        f"{wall / unit_wall:.0f}x wall, {cpu / unit_cpu:.0f}x CPU (target: <= 30 s)"
    )
    print(
        f"optimum {res.duration:.3f} s; lab's arc {lab['duration_s']:.3f} s; "
        f"unshaped thesis law {res.baseline[1].duration if res.baseline else float('nan'):.3f} s; "
        f"kinematic bound {res.kinematic_bound:.3f} s; rigid-body bound "
        f"{res.rigid_body_bound if res.rigid_body_bound is not None else float('nan'):.3f} s"
        + (
            f", with tilt {res.rigid_body_bound_tilt:.3f} s"
            if res.rigid_body_bound_tilt is not None
            else ""
        )
    )
    if res.tilt_angle is not None:
        print(f"max tilt: {np.degrees(np.abs(res.tilt_angle).max()):.2f} deg")
    print(
        f"kinematic use of the optimum: speed {res.evaluation.speed_ratio:.3f}, "
        f"acceleration {res.evaluation.accel_ratio:.3f}"
    )
    for m, p in res.predictions.items():
        print(f"  optimum  {m:9s} peaks [mm]: {np.round(p.peaks * 1e3, 2).tolist()}")
    # independent of the constraint models: from the optimum's joints (FK)
    q = np.vstack([res.q, np.repeat(res.q[-1:], int(round(opts.settle / opts.dt)), 0)])
    t = np.arange(q.shape[0]) * opts.dt
    ms = tray_motions_batch(t, (robot.fk(q) @ tray.flange2tcp)[None], tray)
    for m in ("multimode", "P6D"):
        pk = predict_trays(ms, tray, m)[0].peaks
        print(f"  from its joints {m:9s} [mm]: {np.round(pk * 1e3, 2).tolist()}")
    for m, pk in lab["peaks_mm"].items():
        print(f"  lab's arc {m:9s} peaks [mm]: {np.round(pk, 2).tolist()}")
    if res.solver is not None:
        for i, r in enumerate(res.solver.rounds, 1):
            print(
                f"  IPOPT round {i}: {r['return_status']}, {r['iterations']} iterations, "
                f"{r['wall_s']:.1f} s; {r['duration_s']:.3f} s, check margin "
                f"{r['check_margin']:.4f}"
            )
        print(f"  shooting total {res.solver.wall_s:.1f} s wall")
    if prof is not None:
        pstats.Stats(prof).sort_stats("cumulative").print_stats(12)


if __name__ == "__main__":
    main()
