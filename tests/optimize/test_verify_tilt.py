"""The virtual experiment of a tilted motion: the film's frame and the upright start.

The cameras ride on the container's support, so the film renders the liquid in the
container (TCP) frame. The reference for the direction of the highest wall point is
geometry, not the code: under a quasi-static tilt the liquid is level, so the wall
stands highest where the container axis leans, along ``-(u - (u.a) a)`` with ``u``
world up and ``a`` the axis.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from scipy.special import jnp_zeros

from sloshlab.campaign.virtual_liquid import container_azimuth
from sloshlab.cli.cmd_optimize import _verify_container
from sloshlab.design import DesignOptions, DesignPath, DesignResult, optimize_motion
from sloshlab.design.verify import (
    START_TILT_MAX_HEIGHT,
    filmed_container,
    verdict,
    write_verification_campaign,
)
from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot
from sloshlab.sloshing import Container, motion_from_ee, predict
from sloshlab.sloshing.tray import Tray, TrayContainer, load_tray
from tests.optimize.conftest import Q_START, run_optimize

DT = 0.002


def _smooth(u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Quintic rest-to-rest ramp 0 -> 1 on u in [0, 1] (clipped outside)."""
    s = np.clip(u, 0.0, 1.0)
    return np.asarray(s**3 * (10 - 15 * s + 6 * s**2), dtype=np.float64)


def _precessing_tilt() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A TCP at a fixed point: tilt to 20 deg, the tilt axis turns by 180 deg, hold.

    The TCP also spins about its own axis (0.4 rad, then 0.3 rad more with the turn),
    so its x axis is neither the model axis nor the twist-free frame's.
    """
    t = np.arange(0.0, 8.0 + DT / 2, DT)
    psi = math.radians(20.0) * _smooth(t / 2.0)
    phi = math.pi * _smooth((t - 2.0) / 4.0)
    beta = 0.4 + 0.3 * _smooth((t - 2.0) / 4.0)
    axis = np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)])
    rot = Rotation.from_rotvec(axis * psi[:, None]) * Rotation.from_euler(
        "z", beta[:, None]
    )
    T = np.tile(np.eye(4), (t.size, 1, 1))
    T[:, :3, :3] = rot.as_matrix()
    T[:, :3, 3] = (0.4, 0.1, 0.6)
    return t, T


def _level_azimuth(T: NDArray[np.float64]) -> NDArray[np.float64]:
    """Highest wall point of a level liquid, azimuth in the TCP frame (geometry)."""
    a = T[:, :3, 2]
    up = np.array([0.0, 0.0, 1.0])
    w = -(up - (a @ up)[:, None] * a)
    x = np.einsum("ni,ni->n", w, T[:, :3, 0])
    y = np.einsum("ni,ni->n", w, T[:, :3, 1])
    return np.asarray(np.arctan2(y, x), dtype=np.float64)


def _angle_error_deg(
    a: NDArray[np.float64], b: NDArray[np.float64]
) -> NDArray[np.float64]:
    return np.asarray(np.degrees(np.abs(np.angle(np.exp(1j * (a - b))))))


def test_the_film_direction_is_the_level_liquid_in_the_tilted_container() -> None:
    t, T = _precessing_tilt()
    motion = motion_from_ee(t, T)
    c = Container(0.035, 0.049)
    truth = predict(motion, c, "multimode")
    # quasi-static: held at 20 deg, the liquid is the level surface its 3 modes carry,
    # R tan(psi) sum 2 / (xi_n^2 - 1) (xi_n: zeros of J1')
    xi = jnp_zeros(1, 3)
    level = c.radius * math.tan(math.radians(20.0)) * float(np.sum(2 / (xi**2 - 1)))
    np.testing.assert_allclose(truth.eta[t > 6.5], level, rtol=0.01)
    tilted = t > 0.5
    expected = _level_azimuth(T)
    got = container_azimuth(truth.direction, motion, T)
    err = _angle_error_deg(got, expected)[tilted]
    assert err.max() < 0.5  # measured 0.29 deg
    # the film's former rule, the prediction's direction minus the TCP's yaw, is
    # right only upright: held at 20 deg after the precession it is off by 1.7 deg (the
    # world azimuth is a projection, the TCP's yaw not its turn about the axis); on the
    # frame angle SloshResult.direction carried before the review it was off by 9.1 deg
    yaw = np.unwrap(np.arctan2(T[:, 1, 0], T[:, 0, 0]))
    old = _angle_error_deg(truth.direction - yaw, expected)
    assert old[t > 7.0].min() > 1.0  # measured 1.74 deg


def test_container_azimuth_refuses_mismatched_shapes() -> None:
    t, T = _precessing_tilt()
    motion = motion_from_ee(t, T)
    with pytest.raises(ConfigError, match="samples"):
        container_azimuth(np.zeros(3), motion, T)


def _tilted_start_result(
    dq5: float, *, centre_cup: bool = False
) -> tuple[DesignResult, Tray]:
    """A short wrist-yaw motion of one cup (and a centred one), the wrist pitched by
    ``dq5`` [rad]."""
    robot = get_robot("smartsix")
    cups = [TrayContainer("cup", (0.05, 0.0, 0.0), Container(0.035, 0.049))]
    if centre_cup:
        cups.insert(
            0, TrayContainer("centre", (0.0, 0.0, 0.0), Container(0.035, 0.049))
        )
    tray = Tray(tuple(cups), tool_offset=(0.0, 0.0, 0.106))
    u = np.linspace(0.0, 1.0, 120)[:, None]
    q = (
        Q_START
        + np.array([0.0, 0.0, 0.0, 0.0, dq5, 0.0])
        + u * np.array([0.0, 0.0, 0.0, 0.0, 0.0, -0.8])
    )
    path = DesignPath.from_joints(robot, q, tray.flange2tcp)
    opts = DesignOptions(
        model="multimode",
        check_models=(),
        eta_lim=0.01,
        margin=0.0002,
        shape="trapezoidal",
        settle=0.3,
    )
    return optimize_motion(path, tray, opts, baseline=False), tray


def test_verify_refuses_a_tilted_start_and_films_an_upright_one(tmp_path: Path) -> None:
    # 3 deg of wrist pitch: the level liquid stands R tan(3 deg) = 1.83 mm higher on one
    # side, a rest plane the film would measure from but the models do not
    result, tray = _tilted_start_result(math.radians(3.0))
    pose0 = result.tcp2world[0]
    psi0 = math.acos(pose0[2, 2])
    assert 0.035 * math.tan(psi0) > 10 * START_TILT_MAX_HEIGHT
    with pytest.raises(ConfigError, match=r"cup starts tilted by 3\.0\d deg"):
        write_verification_campaign(tmp_path / "tilted", result, tray, "smartsix")
    assert not (tmp_path / "tilted" / "campaign.yaml").exists()
    upright, tray = _tilted_start_result(0.0)
    camp, k = write_verification_campaign(tmp_path / "up", upright, tray, "smartsix")
    assert camp.is_file() and k == 0


def test_the_verdict_says_when_the_simulated_arm_did_not_follow_the_optimum() -> None:
    # the lab tray's c1 on the tilted arc: the sim's support column met link 4 and the
    # TCP was 12.1 mm off its plan (notes, Session 3b); c3 tracked to 0.22 mm
    result, tray = _tilted_start_result(0.0)
    row = {"model": "multimode", "peak_pred_mm": 5.0, "status": "ok"}

    def judge(execute: dict[str, float] | None) -> dict[str, Any]:
        return verdict(
            result,
            tray,
            0,
            measured_peak=0.005,
            measured_u=2e-4,
            rows=[row],
            execute=execute,
        )

    v = judge({"tracking_max_joint_rad": 7.3e-4, "tracking_max_tcp_m": 2.2e-4})
    assert v["executed_as_planned"] is True
    assert v["tracking_max_tcp_mm"] == pytest.approx(0.22)
    v = judge({"tracking_max_joint_rad": 0.0486, "tracking_max_tcp_m": 0.0121})
    assert v["executed_as_planned"] is False
    assert "executed_as_planned" not in judge(None)


LAB_TRAY = Path(__file__).resolve().parents[2] / "examples" / "trays" / "lab_2025.yaml"
FAMILY = ["--family", "translrotdec", "theta=45", "d=0.1", "ty=0.2", "duration=1.0"]


def test_verify_container_names_a_container_of_the_tray(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = [*FAMILY, "--tray", str(LAB_TRAY), "--eta-lim-mm", "15"]
    code, summary = run_optimize(
        [*base, "--verify", "--verify-container", "c9"], tmp_path / "a"
    )
    err = capsys.readouterr().err
    assert code == 1 and not summary
    assert "no container 'c9'" in err and "c1, c2, c3, c4" in err
    code, _ = run_optimize([*base, "--verify-container", "c1"], tmp_path / "b")
    assert code == 1 and "add --verify" in capsys.readouterr().err
    tray = load_tray(LAB_TRAY)
    args = argparse.Namespace(verify=True, verify_container="c3")
    assert _verify_container(args, tray) == 2


def test_the_verdict_says_when_the_filmed_container_was_chosen() -> None:
    result, tray = _tilted_start_result(0.0, centre_cup=True)
    worst = filmed_container(result)
    assert tray.containers[worst].name == "cup"  # off-centre: it sloshes more
    row = {"model": "multimode", "peak_pred_mm": 5.0, "status": "ok"}
    for k, start in ((worst, "closest"), (1 - worst, "chosen")):
        v = verdict(result, tray, k, measured_peak=0.005, measured_u=2e-4, rows=[row])
        assert v["container"] == tray.containers[k].name
        assert v["filmed"].startswith(start)
    assert v["filmed"].endswith("the closest to its limit is cup")
