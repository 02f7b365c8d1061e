"""Kinematics speed: batched IK (all 8 branches) and FK against references, one process.

Targets (issue 2): IK <= 1 us per pose (the C++ opw_kinematics speed), FK <= 0.2 us per
pose, both batched on one core. References run in the same process: py-opw-kinematics
``batch_inverse``/``batch_forward`` (Rust core) and a plain numpy DH chain (``fk_dh``).

Run: ``.venv/bin/python benchmarks/kinematics.py [--n 100000]``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from sloshlab.robots import fk_dh, get_robot
from sloshlab.robots.kinematics import _fk_batched, _ik_batched, _ik_numpy_batched


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=100_000, help="number of poses")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    n = args.n
    robot = get_robot("smartsix")
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], size=(n, 6))
    T = robot.fk(q)
    F = robot.flange_from_opw

    print(
        f"sloshlab kinematics benchmark: {n} random in-limit poses, Smart SiX, best of {args.repeat}"
    )
    print(
        f"numpy {np.__version__}, OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '-')}"
    )
    _ik_batched(robot, T[:10])  # compile (or load from the numba cache) first
    t_ik = best_of(lambda: _ik_batched(robot, T), args.repeat)
    t_ik_np = best_of(lambda: _ik_numpy_batched(robot, T), args.repeat)
    t_ik_pub = best_of(lambda: robot.ik(T), args.repeat)
    t_fk = best_of(lambda: _fk_batched(robot, q, F), args.repeat)
    t_fk_pub = best_of(lambda: robot.fk(q), args.repeat)
    t_fk_dh = best_of(lambda: fk_dh(robot, q), max(1, args.repeat // 2))
    rows = [
        ("sloshlab IK, all 8 branches (compiled core)", t_ik),
        ("sloshlab IK, all 8 branches (NumPy reference)", t_ik_np),
        ("sloshlab IK, all 8 branches (with input checks)", t_ik_pub),
        ("sloshlab FK closed form (core)", t_fk),
        ("sloshlab FK closed form (with input checks)", t_fk_pub),
        ("plain numpy DH-chain FK (fk_dh)", t_fk_dh),
    ]
    ref = {}
    try:
        from py_opw_kinematics import KinematicModel, Robot
        from scipy.spatial.transform import RigidTransform

        p = robot.opw
        other = Robot(
            KinematicModel(
                a1=p.a1,
                a2=p.a2,
                b=p.b,
                c1=p.c1,
                c2=p.c2,
                c3=p.c3,
                c4=p.c4,
                offsets=(0.0,) * 6,
                flip_axes=(True, False, True, True, False, True),
            ),
            degrees=False,
        )
        poses = RigidTransform.from_matrix(T @ np.diag([-1.0, -1.0, 1.0, 1.0]))
        ref["py-opw batch_inverse (1 branch)"] = best_of(
            lambda: other.batch_inverse(poses), max(1, args.repeat // 2)
        )
        ref["py-opw batch_forward"] = best_of(
            lambda: other.batch_forward(q), max(1, args.repeat // 2)
        )
        rows += list(ref.items())
    except ImportError as err:  # dev dependency
        print(f"py-opw-kinematics not available: {err}")
    print(f"{'operation':<50} {'total [ms]':>10} {'per pose [us]':>14}")
    for name, t in rows:
        print(f"{name:<50} {t * 1e3:10.2f} {t / n * 1e6:14.3f}")
    print("ratios (higher = sloshlab faster):")
    if ref:
        print(
            f"  IK: py-opw batch_inverse / sloshlab IK core     = {ref['py-opw batch_inverse (1 branch)'] / t_ik:6.2f}x"
        )
        print(
            f"  FK: py-opw batch_forward / sloshlab FK core     = {ref['py-opw batch_forward'] / t_fk:6.2f}x"
        )
    print(f"  FK: numpy DH chain / sloshlab FK core           = {t_fk_dh / t_fk:6.2f}x")
    print(
        f"targets: IK {t_ik / n * 1e6:.3f} us/pose (target <= 1.0): {'met' if t_ik / n * 1e6 <= 1.0 else 'NOT met'}; "
        f"FK {t_fk / n * 1e6:.3f} us/pose (target <= 0.2): {'met' if t_fk / n * 1e6 <= 0.2 else 'NOT met'}"
    )


if __name__ == "__main__":
    main()
