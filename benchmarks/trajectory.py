"""Benchmark: a 6-axis, 10 s, 500 Hz trajectory with all derivatives, FIR vs ruckig.

Both generate the same rest-to-rest, time-synchronised, jerk-limited move of six axes
(limits chosen so the FIR cascade is time-optimal, T1 >= T2 + T3 and T2 >= T3, and
both durations are ~10 s) and produce every sample at 500 Hz:

* sloshlab: ``fir_trajectory`` (batch; position, velocity, acceleration, jerk);
* ruckig: offline ``Ruckig.calculate`` plus ``Trajectory.at_time`` at every sample
  (position, velocity, acceleration), in the same process.

Run: ``python benchmarks/trajectory.py``. Target: ratio ruckig / sloshlab >= 1.
"""

from __future__ import annotations

import time

import numpy as np

from sloshlab.trajectory import FirStreamer, fir_time_constants, fir_trajectory

DT = 0.002
H = np.array([3.3, -2.5, 2.0, -1.5, 1.0, 0.5])  # rad
V, A, J = 0.35, 1.0, 5.0  # rad/s, rad/s^2, rad/s^3 (all axes)


def best_of(fn, repeat: int = 7, number: int = 5) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def sloshlab_fir() -> np.ndarray:
    T = fir_time_constants([float(np.abs(H).max()), V, A, J])
    tr = fir_trajectory(H, T, dt=DT)
    return tr.derivatives


def ruckig_offline() -> np.ndarray:
    import ruckig

    inp = ruckig.InputParameter(6)
    inp.current_position = [0.0] * 6
    inp.current_velocity = [0.0] * 6
    inp.current_acceleration = [0.0] * 6
    inp.target_position = H.tolist()
    inp.target_velocity = [0.0] * 6
    inp.target_acceleration = [0.0] * 6
    inp.max_velocity = [V] * 6
    inp.max_acceleration = [A] * 6
    inp.max_jerk = [J] * 6
    traj = ruckig.Trajectory(6)
    ruckig.Ruckig(6).calculate(inp, traj)
    n = int(np.ceil(traj.duration / DT)) + 1
    out = np.empty((3, n, 6))
    for k in range(n):
        p, v, a = traj.at_time(k * DT)
        out[0, k], out[1, k], out[2, k] = p, v, a
    return out


def main() -> None:
    fir = sloshlab_fir()
    rk = ruckig_offline()
    n_fir, n_rk = fir.shape[1], rk.shape[1]
    print(
        f"samples: FIR {n_fir} ({(n_fir - 1) * DT:.3f} s, {fir.shape[0]} orders), "
        f"ruckig {n_rk} ({(n_rk - 1) * DT:.3f} s, 3 orders)"
    )
    print(
        f"final position error: FIR {np.abs(fir[0, -1] - H).max():.1e}, "
        f"ruckig {np.abs(rk[0, -1] - H).max():.1e}"
    )
    t_fir = best_of(sloshlab_fir)
    t_rk = best_of(ruckig_offline, repeat=5, number=2)
    print(f"sloshlab fir_trajectory (batch, all derivatives): {t_fir * 1e3:8.3f} ms")
    print(f"ruckig calculate + at_time sampling at 500 Hz:    {t_rk * 1e3:8.3f} ms")
    print(f"ratio ruckig / sloshlab = {t_rk / t_fir:.1f}  (target >= 1)")
    T = fir_time_constants([float(np.abs(H).max()), V, A, J])
    st = FirStreamer(T, dt=DT, initial=np.zeros(6))
    t0 = time.perf_counter()
    for _ in range(n_fir):
        st.step(H)
    t_st = (time.perf_counter() - t0) / n_fir
    print(
        f"(info) FirStreamer online step: {t_st * 1e6:.1f} us per 2 ms cycle, 6 axes, 4 orders"
    )


if __name__ == "__main__":
    main()
