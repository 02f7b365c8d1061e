"""Speed of the sloshing models: fixed-step RK4 against scipy's solve_ivp.

Each model integrates the same 10 s motion sampled at 500 Hz (5000 samples; a
rotating-and-translating path with tilt, C2), once with the compiled fixed-step RK4 and
once with ``solve_ivp`` (RK45, rtol 1e-8) on the same compiled right-hand side, in one
process. Target (issue 4): >= 10 000x real time for every model on one core (10 s of
motion in <= 1 ms) and a batch of 1000 motions in <= 1 s. Prints the ratios.

The experimental NMM (issue 11 H9) is included and is far below the 400x rule: its
right-hand side is a surface quadrature (~50 us), so solve_ivp's overhead no longer
dominates (docs/notes/issue-11.md).

Run: ``python benchmarks/sloshing.py [--quick] [--model NAME ...] [--no-batch]``.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings

import numpy as np

from sloshlab.sloshing import (
    MODEL_NAMES,
    Container,
    motion_from_arrays,
    predict,
    predict_batch,
)
from sloshlab.sloshing._specs import (
    _SPECS,
    EXPERIMENTAL_MODEL_NAMES,
    _limits,
    _n_states,
    _params,
)
from sloshlab.sloshing.integrate import MODEL_IDS, rk4_batch, solve_adaptive

DURATION = 10.0
FS = 500.0


def _motion(phase: float = 0.0) -> object:
    dt = 1.0 / FS
    t = np.arange(0.0, DURATION, dt)
    T = 6.0
    s = np.clip(t / T, 0, 1)
    f = 10 * s**3 - 15 * s**4 + 6 * s**5
    fd = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    fdd = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    th = 4 * np.pi * f + phase
    x = 0.3 * np.sin(th)
    y = 0.3 * np.cos(th) - 0.3
    acc = np.column_stack(
        [
            np.gradient(np.gradient(x, dt), dt),
            np.gradient(np.gradient(y, dt), dt),
            0.5 * fdd,
        ]
    )
    return motion_from_arrays(
        t,
        acc,
        yaw=th,
        yaw_rate=4 * np.pi * fd,
        yaw_acc=4 * np.pi * fdd,
        tilt=0.3 * np.sin(np.pi * f),
        tilt_rate=0.3 * np.pi * fd * np.cos(np.pi * f),
        tilt_acc=0.3
        * np.pi
        * (fdd * np.cos(np.pi * f) - np.pi * fd**2 * np.sin(np.pi * f)),
    )


def _best(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` runs [s] (the machine may be shared: best-of-N)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _best_cpu(fn, repeat: int) -> float:
    """Best process CPU time of ``repeat`` runs [s] (all threads summed)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main() -> None:
    # the benchmark motion tilts on purpose; the tilt-blind models' warning is known
    warnings.filterwarnings("ignore", message="model .* ignores the container tilt")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="skip solve_ivp for slow models"
    )
    parser.add_argument(
        "--model",
        action="append",
        choices=list(_SPECS),
        help="only these models (repeatable; default: every model, experimental too)",
    )
    parser.add_argument("--no-batch", action="store_true", help="skip the batch run")
    args = parser.parse_args()
    os.environ.setdefault("NUMBA_NUM_THREADS", str(os.cpu_count() or 1))
    c = Container()
    motion = _motion()
    U = motion.model_inputs()[None]
    print(
        f"motion: {DURATION:.0f} s at {FS:.0f} Hz ({U.shape[1]} samples); one core for "
        f"single motions; {os.cpu_count()} cores for the batch; load average "
        f"{os.getloadavg()[0]:.1f} (best of N; the machine may be shared)"
    )
    print(
        f"{'model':<13}{'rk4 core [ms]':>14}{'cpu [ms]':>10}{'predict [ms]':>14}"
        f"{'x real time':>13}"
        f"{'solve_ivp [ms]':>16}{'ratio':>9}{'max|d eta| [um]':>17}"
    )
    for name in args.model or (MODEL_NAMES + EXPERIMENTAL_MODEL_NAMES):
        spec = _SPECS[name]
        # NMM's right-hand side is ~100x dearer (surface quadrature): fewer repeats
        reps = 3 if name in EXPERIMENTAL_MODEL_NAMES else 20
        p, _ = _params(spec, c)
        n = _n_states(spec, p)
        n_check, limit = _limits(spec, c, p)
        x0 = np.zeros((1, n))
        if spec.rhs == "pend_zy":
            x0[0, 0] = 1e-4
        mid = MODEL_IDS[spec.rhs]

        def core(mid=mid, x0=x0, p=p, n_check=n_check, limit=limit) -> None:
            rk4_batch(mid, 0.0, motion.dt, U, x0, p[None], n_check=n_check, limit=limit)

        core()
        t_core = _best(core, reps)
        t_cpu = _best_cpu(core, reps)
        res = predict(motion, c, name, ignore_errors=True)
        t_pred = _best(
            lambda name=name: predict(motion, c, name, ignore_errors=True), 5
        )
        if args.quick and name not in ("NL2", "P2", "multimode"):
            print(
                f"{name:<13}{t_core * 1e3:>14.3f}{t_cpu * 1e3:>10.3f}{t_pred * 1e3:>14.3f}"
                f"{DURATION / t_core:>13.0f}{'-':>16}{'-':>9}{'-':>17}"
            )
            continue
        t0 = time.perf_counter()
        X, ok, _ = solve_adaptive(
            mid, motion.t, U[0], x0[0], p, method="RK45", rtol=1e-8, atol=1e-12
        )
        t_ivp = time.perf_counter() - t0
        ref = predict(motion, c, name, method="adaptive", ignore_errors=True)
        diff = (
            np.nanmax(np.abs(ref.eta - res.eta)) * 1e6 if res.success and ok else np.nan
        )
        note = "" if res.success else "  (rk4 diverged: singular at rest)"
        print(
            f"{name:<13}{t_core * 1e3:>14.3f}{t_cpu * 1e3:>10.3f}{t_pred * 1e3:>14.3f}"
            f"{DURATION / t_core:>13.0f}{t_ivp * 1e3:>16.1f}{t_ivp / t_core:>9.0f}{diff:>17.3f}{note}"
        )
    if args.no_batch:
        return
    # batch of 1000 motions (different phases) on one grid
    B = 1000
    motions = [_motion(phase=2 * np.pi * k / B) for k in range(B)]
    for name in ("NL2", "L2", "P2", "NLtilt", "multimode"):
        predict_batch(motions[:8], c, name)
        t_b = _best(lambda n=name: predict_batch(motions, c, n), 2)
        c_b = _best_cpu(lambda n=name: predict_batch(motions, c, n), 1)
        print(
            f"batch of {B} motions, {name:<9}: {t_b:.3f} s wall, {c_b:.3f} s CPU "
            f"({B * DURATION / t_b:,.0f}x real time)"
        )


if __name__ == "__main__":
    main()
