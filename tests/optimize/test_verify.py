"""The virtual experiment: the campaign it writes, and ``optimize --verify`` end to end."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sloshlab.design import DesignOptions, DesignPath, DesignResult, optimize_motion
from sloshlab.design.verify import (
    filmed_container,
    verdict,
    write_verification_campaign,
)
from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot
from sloshlab.robots.path import solve_relative_tcp_path
from sloshlab.sloshing import Container
from sloshlab.sloshing.tray import Tray, TrayContainer
from sloshlab.trajectory.io import EETrajectory, read_ee_csv, read_joint_csv
from tests.optimize.conftest import Q_START, run_optimize

#: Start of the lab's 2025 arc (first row of TO_arc_0.015eta_lim_4containers_180_deg.csv).


@pytest.fixture(scope="module")
def tray_optimum() -> tuple[DesignResult, Tray]:
    """A yawing tray: the centred cup barely sloshes, the outer one does."""
    robot = get_robot("smartsix")
    tray = Tray(
        (
            TrayContainer("centre", (0.0, 0.0, 0.0), Container(0.035, 0.049)),
            TrayContainer("outer", (0.1, -0.05, 0.0), Container(0.035, 0.049)),
        ),
        tool_offset=(0.0, 0.0, 0.106),
    )
    u = np.linspace(0.0, 1.0, 150)[:, None]
    q = Q_START + u * np.array([0.0, 0.0, 0.0, 0.0, 0.0, -1.2])  # wrist yaw only
    path = DesignPath.from_joints(robot, q, tray.flange2tcp)
    opts = DesignOptions(
        model="L2",
        check_models=("multimode",),
        eta_lim=0.005,
        margin=0.0002,
        shape="trapezoidal",
        settle=0.5,
    )
    return optimize_motion(path, tray, opts, baseline=False), tray


def test_the_campaign_films_the_worst_container_on_its_own_path(
    tmp_path: Path, tray_optimum: tuple[DesignResult, Tray]
) -> None:
    result, tray = tray_optimum
    mm = result.predictions["multimode"].peaks
    assert mm[1] > 2 * mm[0]  # the outer cup sloshes, the centred one hardly
    camp_file, k = write_verification_campaign(tmp_path, result, tray, "smartsix")
    assert k == filmed_container(result) == 1
    from sloshlab.campaign import load_campaign

    camp, points = load_campaign(camp_file)
    assert len(points) == 1 and camp.backend == "sim"
    assert camp.tool_offset == pytest.approx((0.1, -0.05, 0.106), abs=1e-12)
    assert camp.radius == 0.035 and camp.fill_height == 0.049
    assert "multimode" in camp.models
    (m,) = camp.motions
    assert m.film and m.ee_csv == (tmp_path / "ee_outer.csv").resolve()
    np.testing.assert_allclose(m.start_q, result.q[0], rtol=0, atol=1e-12)
    # the campaign's path solver, from the start with the container as its tool,
    # gives back the optimised joints: the arm executes the optimum
    robot = get_robot("smartsix")
    tool = np.eye(4)
    tool[:3, 3] = camp.tool_offset
    ee = read_ee_csv(m.ee_csv)
    jp = solve_relative_tcp_path(
        robot,
        EETrajectory(t=ee.t, pose=ee.pose).transforms(),
        m.start_q,
        tool=tool,
        t=ee.t,
    )
    np.testing.assert_allclose(jp.q, result.q, rtol=0, atol=1e-7)
    # the outer cup's own path: its centre moves (the TCP's does not under pure yaw)
    assert np.abs(ee.pose[:, :3]).max() > 0.05


def test_verdict_refuses_a_nan_measurement(
    tray_optimum: tuple[DesignResult, Tray],
) -> None:
    result, tray = tray_optimum
    with pytest.raises(ConfigError, match="not finite"):
        verdict(result, tray, 1, measured_peak=math.nan, measured_u=0.0, rows=[])
    with pytest.raises(ConfigError, match="eta_u"):
        verdict(result, tray, 1, measured_peak=0.004, measured_u=-1e-4, rows=[])
    v = verdict(result, tray, 1, measured_peak=0.0046, measured_u=0.0003, rows=[])
    assert v["within_limit"] and not v["within_limit_with_u"]  # 4.6 + 0.6 > 5 mm
    assert v["reference_within_limit"] is None  # no campaign rows given
    with pytest.raises(ConfigError, match="out of range"):
        write_verification_campaign(
            Path("unused"), result, tray, "smartsix", container=2
        )


def test_optimize_verify_end_to_end(tmp_path: Path) -> None:
    """One container, a short TranslRotDec: executed, filmed, measured, judged."""
    out = tmp_path / "out"
    code, s = run_optimize(
        [
            "--family",
            "translrotdec",
            "theta=30",
            "d=0.1",
            "ty=0.15",
            "duration=0.8",
            "idle=0.1",
            "--radius-m",
            "0.049",
            "--fill-height-m",
            "0.08",
            "--eta-lim-mm",
            "10",
            "--model",
            "L2",
            "--check-model",
            "none",
            "--shape",
            "trapezoidal",
            "--settle-s",
            "0.6",
            "--verify",
        ],
        out,
    )
    v = s["verification"]
    assert code == (0 if v["within_limit"] else 3)
    assert v["container"] == "c1" and v["eta_lim_mm"] == pytest.approx(10.0)
    # the simulated arm tracks the optimum: the prediction from its achieved joints is
    # the optimiser's within 3 %
    pred = s["containers"][0]["peak_pred_mm"]
    assert v["predicted_mm"]["L2"] == pytest.approx(pred, rel=1e-9)
    assert v["achieved"]["L2"]["peak_pred_mm"] == pytest.approx(pred, rel=0.03)
    # the videos were measured: a real peak with a real uncertainty, close to the
    # rendered liquid (the multimode reference of the achieved motion)
    assert 0.0 < v["eta_u_mm"] < 2.0
    truth = v["achieved"]["multimode"]["peak_pred_mm"]
    assert abs(v["measured_peak_mm"] - truth) < 0.35 * truth
    assert v["measurement_rms_mm"] < 3.0
    assert v["reference_within_limit"] == (truth <= 10.0)
    assert (out / "verify" / "campaign.yaml").is_file()
    assert (out / "verify" / "results.csv").is_file()
    assert "Virtual experiment" in (out / "report.md").read_text()
    jt = read_joint_csv(out / "joints.csv")
    assert jt.t[-1] == pytest.approx(s["duration_s"])
