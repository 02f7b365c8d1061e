"""The robustness sweep: any executor's map gives the serial rows.

The Dask path (the campaign's LocalCluster) is tested end to end through the CLI in
``test_cmd_optimize.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sloshlab.design import DesignOptions, DesignPath, DesignResult, optimize_motion
from sloshlab.design.optimize import RobustRanges
from sloshlab.design.optimize import robustness_sweep as serial_reference
from sloshlab.design.robustness import robustness_sweep, sweep_tasks
from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot
from sloshlab.sloshing import Container
from sloshlab.sloshing.tray import Tray, TrayContainer

#: Start of the lab's 2025 arc (first row of TO_arc_0.015eta_lim_4containers_180_deg.csv).
Q_START = np.array([1.9191434, -0.329823, -2.0862852, 0.0, -1.7564623, 1.8224493])


@pytest.fixture(scope="module")
def optimum() -> tuple[DesignResult, DesignPath, Tray]:
    robot = get_robot("smartsix")
    tray = Tray(
        (
            TrayContainer("a", (0.08, 0.08, 0.0), Container(0.035, 0.049)),
            TrayContainer("b", (-0.08, -0.08, 0.0), Container(0.035, 0.04)),
        ),
        tool_offset=(0.0, 0.0, 0.106),
    )
    u = np.linspace(0.0, 1.0, 150)[:, None]
    q = Q_START + u * np.array([-0.6, 0.0, 0.0, 0.0, 0.0, -0.2])
    path = DesignPath.from_joints(robot, q, tray.flange2tcp)
    opts = DesignOptions(
        model="L2",
        check_models=("NL2",),
        eta_lim=0.006,
        margin=0.0002,
        shape="trapezoidal",
        settle=0.5,
    )
    return optimize_motion(path, tray, opts, baseline=False), path, tray


def test_serial_sweep_equals_the_reference_loop_for_every_chunking(
    optimum: tuple[DesignResult, DesignPath, Tray],
) -> None:
    result, path, tray = optimum
    ref = serial_reference(result, path, tray)
    assert len(ref) == 2 * 26  # 2 models x the 26 variants around the nominal liquid
    for size in (1, 5, 26):
        assert robustness_sweep(result, path, tray, chunk_size=size) == ref

    # an executor that evaluates the chunks in another order but returns them in order
    def reversed_map(f: Any, tasks: Any) -> list[Any]:
        return [f(t) for t in reversed(tasks)][::-1]

    assert robustness_sweep(result, path, tray, map_fn=reversed_map) == ref


def test_rows_follow_their_definition(
    optimum: tuple[DesignResult, DesignPath, Tray],
) -> None:
    result, path, tray = optimum
    ranges = RobustRanges(omega_rel=0.1, zeta_scale=(0.5, 2.0), fill_rel=0.05)
    rows = robustness_sweep(result, path, tray, ranges, models=["L2"])
    assert [r["model"] for r in rows] == ["L2"] * 26
    assert len({r["variant"] for r in rows}) == 26
    assert "omega x1, zeta x1, fill x1" not in {r["variant"] for r in rows}
    for r in rows:
        margin = min(
            lim - pk for lim, pk in zip(result.eta_lim, r["peaks_m"], strict=True)
        )
        assert r["worst_margin_m"] == pytest.approx(margin, abs=1e-15)
        assert r["ok"] == (margin >= 0)
    # a stiffer, better damped liquid never sloshes more here than a softer, lighter one
    by = {r["variant"]: r["peaks_m"] for r in rows}
    assert max(by["omega x1.1, zeta x2, fill x1"]) < max(
        by["omega x0.9, zeta x0.5, fill x1"]
    )


def test_a_short_executor_is_an_error(
    optimum: tuple[DesignResult, DesignPath, Tray],
) -> None:
    result, path, tray = optimum
    with pytest.raises(ConfigError, match="returned 1 chunks for"):
        robustness_sweep(result, path, tray, map_fn=lambda f, ts: [f(ts[0])])
    with pytest.raises(ConfigError, match="chunk_size must be >= 1"):
        sweep_tasks(result, path, tray, chunk_size=0)
