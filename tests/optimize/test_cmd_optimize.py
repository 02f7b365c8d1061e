"""``sloshlab optimize`` end to end on a small joint path, and its error paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sloshlab.cli.main import main
from sloshlab.robots import get_robot
from sloshlab.trajectory.io import absolute_tcp_poses, read_ee_csv, read_joint_csv
from tests.optimize.conftest import Q_START, run_optimize


@pytest.fixture
def joint_path(tmp_path: Path) -> Path:
    u = np.linspace(0.0, 1.0, 150)[:, None]
    q = Q_START + u * np.array([-0.6, 0.0, 0.0, 0.0, 0.0, -0.1])
    q = np.vstack([np.repeat(q[:1], 20, axis=0), q, np.repeat(q[-1:], 20, axis=0)])
    f = tmp_path / "path_joint.csv"
    np.savetxt(f, q, delimiter=";")
    return f


def test_optimize_writes_the_motion_and_its_summary(
    tmp_path: Path, joint_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tray = Path(__file__).resolve().parents[2] / "examples" / "trays" / "lab_2025.yaml"
    out = tmp_path / "out"
    code, s = run_optimize(
        [
            str(joint_path),
            "--joints",
            "--tray",
            str(tray),
            "--eta-lim-mm",
            "6",
            "--model",
            "L2",
            "--check-model",
            "none",
            "--shape",
            "trapezoidal",
            "--settle-s",
            "0.6",
        ],
        out,
    )
    assert code == 0
    assert s["model"] == "L2"
    assert [c["name"] for c in s["containers"]] == ["c1", "c2", "c3", "c4"]
    assert all(c["peak_pred_mm"] <= 15.0 - 0.5 + 1e-9 for c in s["containers"])
    assert all(
        c["eta_lim_mm"] == pytest.approx(15.0) for c in s["containers"]
    )  # the file's own limits win over --eta-lim-mm
    # joints: t, q1..q6 from the path start, duration as reported
    jt = read_joint_csv(out / "joints.csv")
    np.testing.assert_allclose(jt.q[0], Q_START, rtol=0, atol=1e-6)
    assert jt.t[-1] == pytest.approx(s["duration_s"])
    # ee.csv is relative to the start TCP pose and reproduces the joints' FK
    ee = read_ee_csv(out / "ee.csv")
    np.testing.assert_allclose(ee.pose[0], [0, 0, 0, 0, 0, 0, 1], rtol=0, atol=1e-12)
    robot = get_robot("smartsix")
    tool = np.eye(4)
    tool[2, 3] = 0.106
    start = robot.fk(jt.q[0]) @ tool
    tcp = absolute_tcp_poses(ee.transforms(), start)
    np.testing.assert_allclose(tcp, robot.fk(jt.q) @ tool, rtol=0, atol=1e-9)
    # eta.csv: t and one column per container, over the motion and the settle time
    header = (out / "eta.csv").read_text().splitlines()[0]
    assert header == "t,eta_c1,eta_c2,eta_c3,eta_c4"
    eta = np.loadtxt(out / "eta.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(
        eta[:, 1:].max(axis=0) * 1e3,
        [c["peak_pred_mm"] for c in s["containers"]],
        rtol=1e-6,
    )
    assert "duration" in (out / "report.md").read_text()
    assert '"duration_s"' in capsys.readouterr().out


def test_bad_tray_file_exits_1_naming_the_key(
    tmp_path: Path, joint_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "tray.yaml"
    bad.write_text("containers: [{position_m: [0, 0, 0], radius_m: 0.03}]\n")
    code = main(
        [
            "optimize",
            str(joint_path),
            "--joints",
            "--tray",
            str(bad),
            "-o",
            str(tmp_path / "o"),
        ]
    )
    assert code == 1
    err = capsys.readouterr().err
    assert "tray.yaml" in err and "fill_height_m" in err


def test_bad_q0_and_unknown_model_exit_1(
    tmp_path: Path, joint_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ee = tmp_path / "ee.csv"
    ee.write_text("0;0;0;0;0;0;0;1\n0.002;0;0;0;0;0;0;1\n")
    assert main(["optimize", str(ee), "--q0", "1,2,3", "-o", str(tmp_path / "o")]) == 1
    assert "--q0 needs 6" in capsys.readouterr().err
    assert (
        main(
            [
                "optimize",
                str(joint_path),
                "--joints",
                "--model",
                "XX",
                "-o",
                str(tmp_path / "o"),
            ]
        )
        == 1
    )
    assert "unknown sloshing model 'XX'" in capsys.readouterr().err


def test_single_container_on_an_ee_path_keeps_the_path(tmp_path: Path) -> None:
    from sloshlab.frames import quat_from_matrix, rot_z
    from sloshlab.trajectory.io import write_ee_csv

    u = np.linspace(0.0, 1.0, 200)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    pose = np.zeros((u.size, 7))
    pose[:, 1] = 0.2 * s
    pose[:, 3:] = quat_from_matrix(rot_z(np.radians(30.0) * s))
    src = tmp_path / "ee_in.csv"
    write_ee_csv(src, u * 2.0, pose, layout="thesis")
    out = tmp_path / "out"
    code, summary = run_optimize(
        [
            str(src),
            "--q0",
            "translrotdec",
            "--tool-offset-m",
            "0,0,0.08",
            "--radius-m",
            "0.049",
            "--fill-height-m",
            "0.08",
            "--eta-lim-mm",
            "5",
            "--model",
            "L2",
            "--check-model",
            "none",
            "--shape",
            "trapezoidal",
            "--settle-s",
            "0.6",
        ],
        out,
    )
    assert code == 0
    assert summary["containers"][0]["eta_lim_mm"] == pytest.approx(5.0)
    assert summary["containers"][0]["peak_pred_mm"] <= 4.5 + 1e-9
    ee = read_ee_csv(out / "ee.csv")
    # same path: the optimised motion ends where the input ends, in the same frame
    np.testing.assert_allclose(ee.pose[-1, :3], pose[-1, :3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(
        abs(ee.pose[-1, 3:] @ pose[-1, 3:]), 1.0, rtol=0, atol=1e-9
    )


FAMILY = ["theta=45", "d=0.1", "ty=0.2", "duration=1.0", "idle=0.2"]
CHEAP = [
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
]


def test_a_family_gives_the_optimum_of_its_ee_file(tmp_path: Path) -> None:
    """``--family NAME k=v`` == ``sloshlab trajectory NAME`` to a file, then optimise."""
    ee = tmp_path / "trd.csv"
    assert (
        main(
            [
                "trajectory",
                "translrotdec",
                "--theta",
                "45",
                "--d",
                "0.1",
                "--ty",
                "0.2",
                "--duration",
                "1.0",
                "--idle",
                "0.2",
                "-o",
                str(ee),
            ]
        )
        == 0
    )
    from_file, from_family = tmp_path / "file", tmp_path / "family"
    q0 = ["--q0", "translrotdec"]  # the family's own start configuration
    code_a, a = run_optimize([str(ee), *q0, *CHEAP], from_file)
    fam = ["--family", "translrotdec", *FAMILY]
    code_b, b = run_optimize([*fam, *CHEAP], from_family)
    assert code_a == code_b == 0
    assert b["duration_s"] == pytest.approx(a["duration_s"], abs=1e-9)
    assert b["containers"][0]["peak_pred_mm"] == pytest.approx(
        a["containers"][0]["peak_pred_mm"], rel=1e-6
    )
    ja, jb = (
        read_joint_csv(from_file / "joints.csv"),
        read_joint_csv(from_family / "joints.csv"),
    )
    np.testing.assert_allclose(jb.q, ja.q, rtol=0, atol=1e-8)
    # the family's start configuration is the robot's 'translrotdec' one
    robot = get_robot("smartsix")
    np.testing.assert_allclose(
        jb.q[0], robot.start_configurations["translrotdec"], rtol=0, atol=1e-9
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--family", "rotdek", "theta=90", "d=0.1"], "did you mean 'rotdec'"),
        (["--family", "rotdec", "theta=90"], "d: missing required parameter [m]"),
        (["--family", "rotdec", "theta=90", "d"], "expected KEY=VALUE, got 'd'"),
        (["--family", "rotdec", "theta=90", "d=0.1", "d=0.2"], "d given twice"),
        (["--family", "rotdec", "theta=90", "d=0.1", "speed=2"], "speed"),
        (["--family", "rotdec", "theta=90", "d=49000"], "another unit"),
        (["--family", "rotdec", "theta=90", "d=0.1", "--joints"], "--joints"),
        (["ee.csv", "--family", "rotdec", "theta=90", "d=0.1"], "one of the two"),
        (["--family", "rotdec", "theta=90", "d=0.1", "--workers", "2"], "--sweep"),
        (
            ["--family", "rotdec", "theta=90", "d=0.1", "--sweep", "--workers", "0"],
            "--workers must be >= 1",
        ),
    ],
)
def test_family_and_executor_errors_exit_1(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    args: list[str],
    message: str,
) -> None:
    assert main(["optimize", *args, "-o", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert message in err
    assert not (tmp_path / "o").exists()


def test_sweep_on_a_local_dask_cluster_gives_the_serial_rows(
    tmp_path: Path, joint_path: Path
) -> None:
    """``--sweep --workers 1`` (the campaign's LocalCluster) == ``--sweep`` serial."""
    pytest.importorskip("distributed")
    common = [str(joint_path), "--joints", *CHEAP, "--sweep"]
    code_a, a = run_optimize(common, tmp_path / "serial")
    code_b, b = run_optimize([*common, "--workers", "1"], tmp_path / "dask")
    assert code_a == code_b == 0
    ra, rb = a["robustness_sweep"], b["robustness_sweep"]
    assert ra["executor"] == "serial"
    assert rb["executor"] == "dask, local cluster of 1 workers"
    assert len(ra["rows"]) == 26 and rb["rows"] == ra["rows"]
    assert rb["worst_margin_mm"] == ra["worst_margin_mm"]
