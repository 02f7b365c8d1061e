"""What bounds the tilted arc (issue 13, Session 3c): the spline law's kinematic optimum.

On the lab's 2025 arc path (the forward kinematics of
``motions/multicontainer_2025/TO_arc_0.015eta_lim_4containers_180_deg.csv``, the lab's
4-container tray), prints the rigid-body knot-law bound (no tilt) and, for each tilt
factor asked for, the shortest spline law (:mod:`sloshlab.design.spline`) under the
joint limits alone (no sloshing model): the same search ``sloshlab optimize --shape
spline`` runs for its "rigid-body bound with tilt", from the same warm starts. A local
search (COBYLA): an upper estimate of the law's bound.

Needs the lab data (``SLOSHLAB_SHARED`` or ../shared). Run:
``python benchmarks/arc_bound.py [--weights 10] [--restarts 1] [--tilt-smoothing-s 0.04]
off 0.1 0.5 1``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

from _lab_arc import lab_arc

from sloshlab.design import DesignOptions, evaluate_candidates
from sloshlab.design.ocp import rigid_body_bound
from sloshlab.design.optimize import (
    SPLINE_WARM_SMOOTHING,
    Evaluation,
    _Counter,
    _limits,
    _smoothed_law,
)
from sloshlab.design.spline import (
    SplineLaw,
    spline_from_law,
    spline_from_progress,
    spline_optimize,
)


def main() -> None:
    """Print the kinematic optimum of the spline law per tilt factor."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("tilts", nargs="+", help="tilt factors in [0, 1], or off")
    ap.add_argument("--weights", type=int, default=10)
    ap.add_argument("--restarts", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=250)
    ap.add_argument("--tilt-smoothing-s", type=float, default=0.04)
    args = ap.parse_args()
    arc = lab_arc()
    tray, path = arc.tray, arc.path
    nw = args.weights
    for text in args.tilts:
        k = None if text == "off" else float(text)
        opts = DesignOptions(
            shape="spline",
            tilt=k,
            tilt_smoothing=args.tilt_smoothing_s,
            model="multimode",
            check_models=(),
            spline_weights=nw,
            ocp_restarts=args.restarts,
            ocp_iterations=args.iterations,
        )
        t0 = time.perf_counter()
        knot = rigid_body_bound(path, opts, n_knots=20)
        warm = [
            SplineLaw(knot.total, (1.0,) * nw),
            spline_from_law(knot, opts.dt, nw),
            *(
                spline_from_progress(
                    _smoothed_law(knot.profile(opts.dt), opts.dt, w)[0], opts.dt, nw
                )
                for w in SPLINE_WARM_SMOOTHING
            ),
        ]

        def evaluate(
            laws: Sequence[SplineLaw], o: DesignOptions = opts
        ) -> list[Evaluation]:
            return evaluate_candidates(path, tray, laws, o, sloshing=False)

        counter = _Counter()
        _law, ev = spline_optimize(
            path,
            evaluate,
            opts,
            _limits(tray, opts),
            warm,
            counter,
        )
        print(
            f"tilt {text}: knot-law bound (no tilt) {knot.duration(opts.dt):.3f} s, "
            f"spline law ({nw} weights) {ev.duration:.3f} s "
            f"(speed {ev.speed_ratio:.3f}, accel {ev.accel_ratio:.3f}; "
            f"{counter.n} evaluations, {time.perf_counter() - t0:.1f} s)"
        )


if __name__ == "__main__":
    main()
