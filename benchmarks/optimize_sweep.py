"""Speed of the robustness sweep of an arc optimum: serial vs the campaign's Dask path.

The motion is the thesis-law optimum (``--shape trapezoidal``) on the lab's 2025 arc
path (the forward kinematics of ``TO_arc_0.015eta_lim_4containers_180_deg.csv``), the
lab's 4-container tray, NL2 with multimode as check model (the defaults of ``sloshlab
optimize``). The sweep is 26 liquid variants x 2 models = 52 predictions of the 4
containers. Printed, wall and CPU (this process) for: serial; a new local Dask cluster
of ``--workers`` processes (start, the workers' imports and JIT included, as one
``sloshlab optimize --sweep --workers N`` pays); the same cluster warm (a second
sweep). The rows of every run are checked identical to the serial rows.

Needs the lab data (``SLOSHLAB_SHARED`` or ../shared) and the ``campaign`` extra. Run:
``python benchmarks/optimize_sweep.py [--workers 2]``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from _lab_arc import lab_arc

from sloshlab.campaign.run import dask_client
from sloshlab.design import DesignOptions, optimize_motion
from sloshlab.design.robustness import robustness_sweep


def main() -> None:
    """Run the benchmark and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    arc = lab_arc()
    tray, path = arc.tray, arc.path
    result = optimize_motion(
        path, tray, DesignOptions(shape="trapezoidal"), baseline=False
    )
    print(f"optimum: {result.duration:.3f} s (thesis law)")
    t0, c0 = time.perf_counter(), time.process_time()
    serial = robustness_sweep(result, path, tray)
    ws, cs = time.perf_counter() - t0, time.process_time() - c0
    print(
        f"serial:                 wall {ws:6.2f} s  cpu {cs:6.2f} s  ({len(serial)} rows)"
    )
    t0, c0 = time.perf_counter(), time.process_time()
    client = dask_client(args.workers)
    try:

        def dask_map(f: Any, tasks: Any) -> Any:
            return client.gather(client.map(f, tasks, pure=False))

        size = max(1, -(-26 // (2 * args.workers)))
        cold = robustness_sweep(result, path, tray, map_fn=dask_map, chunk_size=size)
        wc, cc = time.perf_counter() - t0, time.process_time() - c0
        t0, c0 = time.perf_counter(), time.process_time()
        warm = robustness_sweep(result, path, tray, map_fn=dask_map, chunk_size=size)
        ww, cw = time.perf_counter() - t0, time.process_time() - c0
    finally:
        client.close()
        client.cluster.close()
    assert cold == serial and warm == serial, "Dask rows differ from the serial rows"
    n = args.workers
    print(f"dask {n} workers, cold:  wall {wc:6.2f} s  cpu {cc:6.2f} s (this process)")
    print(f"dask {n} workers, warm:  wall {ww:6.2f} s  cpu {cw:6.2f} s (this process)")
    print(f"warm / serial wall: {ww / ws:.2f}; rows identical: True")


if __name__ == "__main__":
    main()
