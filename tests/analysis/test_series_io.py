"""Reading, checking and repairing sloshing-height series."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from sloshlab.analysis import (
    Series,
    check_unit_consistency,
    read_predictions,
    read_series_csv,
    repair_gaps,
    write_series_csv,
)
from sloshlab.errors import ConfigError, DataFileError, ShapeError

LAB = "measured/video_sloshing_2024/RD_2D_0.3m_6.3s_720deg_eta.csv"


def _write(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


def test_reads_lab_measurement_in_si(matrix_dir: Path) -> None:
    path = matrix_dir / LAB
    s = read_series_csv(path)
    with path.open() as fh:
        raw = list(csv.DictReader(fh))
    # INDEX.md: 1969 frames, max eta 25.69 mm, min -5.96 mm
    assert s.t.size == len(raw) == 1969
    assert s.eta.max() * 1e3 == pytest.approx(25.69, abs=0.005)
    assert s.eta.min() * 1e3 == pytest.approx(-5.96, abs=0.005)
    np.testing.assert_allclose(
        s.eta, [float(r["eta_mm"]) * 1e-3 for r in raw], rtol=0, atol=0
    )
    np.testing.assert_allclose(
        s.t, [float(r["t_frame_over_60_s"]) for r in raw], atol=1e-6
    )
    assert s.repair is None and s.name == path.stem
    # a 59.94 fps clock from the frame column
    s2 = read_series_csv(path, fps=59.94)
    assert s2.t[-1] == pytest.approx(1968 / 59.94)


def test_roundtrip(tmp_path: Path, rng: np.random.Generator) -> None:
    t = np.arange(0.0, 3.0, 0.002)
    s = Series(t, rng.normal(0, 0.01, t.size), "NL1")
    back = read_series_csv(write_series_csv(tmp_path / "NL1.csv", s))
    assert back.name == "NL1"
    np.testing.assert_allclose(back.t, s.t, rtol=1e-9, atol=0)
    np.testing.assert_allclose(back.eta, s.eta, rtol=1e-8, atol=1e-15)


def test_mm_and_m_columns_agree(tmp_path: Path) -> None:
    a = read_series_csv(_write(tmp_path / "a.csv", "t_s,eta_mm", ["0,1.5", "0.1,2.5"]))
    b = read_series_csv(
        _write(tmp_path / "b.csv", "t_s,eta_m", ["0,0.0015", "0.1,0.0025"])
    )
    np.testing.assert_allclose(a.eta, b.eta, rtol=1e-12, atol=0)


def test_repair_interpolates_and_reports() -> None:
    t = np.arange(10) * 0.1
    eta = np.array([np.nan, 1.0, 2.0, np.nan, np.nan, 5.0, 6.0, 7.0, 8.0, np.nan])
    t2, e2, rep = repair_gaps(t, eta, max_gap=0.31)
    # hand-computed: the 0.3-0.4 s hole lies on the line through (0.2, 2) and (0.5, 5)
    np.testing.assert_allclose(e2, [1, 2, 3, 4, 5, 6, 7, 8], rtol=0, atol=1e-12)
    np.testing.assert_allclose(t2, t[1:9], rtol=0, atol=0)
    assert rep.filled == ((0.30000000000000004, 0.4, 2),)
    assert (rep.trimmed_head, rep.trimmed_tail, rep.n_interpolated) == (1, 1, 2)
    assert "interpolated 2 sample(s)" in rep.describe()
    assert "dropped 1 leading and 1 trailing" in rep.describe()


def test_repair_reinserts_missing_frames() -> None:
    t = np.delete(np.arange(20) / 60, [5, 6, 7])
    t2, e2, rep = repair_gaps(t, 2.0 * t)
    assert rep.inserted == 3 and rep.n_interpolated == 3
    np.testing.assert_allclose(t2, np.arange(20) / 60, rtol=0, atol=1e-12)
    np.testing.assert_allclose(e2, 2.0 * t2, rtol=0, atol=1e-12)


def test_repair_refuses_long_holes_and_bad_times() -> None:
    t = np.arange(100) / 60
    eta = np.ones(100)
    eta[10:40] = np.nan  # 0.5 s hole
    with pytest.raises(ShapeError, match="more than max_gap"):
        repair_gaps(t, eta)
    with pytest.raises(ShapeError, match="strictly increasing"):
        repair_gaps(t[::-1], np.ones(100))
    with pytest.raises(ShapeError, match="fewer than two valid"):
        repair_gaps(t, np.full(100, np.nan))
    with pytest.raises(ShapeError, match="infinite"):
        repair_gaps(t, np.r_[np.inf, np.ones(99)])
    with pytest.raises(ConfigError, match="max_gap"):
        repair_gaps(t, eta, max_gap=0)


def test_csv_with_nan_is_repaired_or_refused(tmp_path: Path) -> None:
    rows = [f"{k},{k / 60:.6f},{'nan' if k in (4, 5) else k * 0.1}" for k in range(20)]
    rows[7] = "7,0.116667,"  # an empty cell is missing too
    path = _write(tmp_path / "m.csv", "frame,t_frame_over_60_s,eta_mm", rows)
    s = read_series_csv(path)
    assert s.repair is not None and s.repair.n_interpolated == 3
    # t is written to 1 us, so the interpolated values are exact to ~1e-5 mm only
    np.testing.assert_allclose(s.eta * 1e3, np.arange(20) * 0.1, rtol=0, atol=1e-5)
    with pytest.raises(DataFileError, match="non-finite"):
        read_series_csv(path, repair=False)


@pytest.mark.parametrize(
    ("header", "rows", "match"),
    [
        ("t_s,eta", ["0,1", "1,2"], "are the values in mm but labelled m"),
        ("t_s,eta_foo", ["0,1", "1,2"], "do not say their unit"),
        ("t_s,height_mm", ["0,1", "1,2"], "no sloshing-height column"),
        ("x,eta_mm", ["0,1", "1,2"], "no time column"),
        ("t_s,eta_mm", ["0,1"], "expected 2 or more"),
        ("t_s,eta_mm", ["0,1", "0.1,abc", "0.2,3"], "row 3.*'abc' is not a number"),
        ("t_s,eta_mm", ["0,1", ",2", "0.2,3"], "line 3: the time is missing"),
        ("t_s,eta_mm", ["0,1", "0.2,2", "0.1,3"], "strictly increasing"),
        ("t_s,eta_m", ["0,12.5", "0.1,25.7"], "are the values in mm but labelled m"),
        ("t_s,eta_mm,eta_sim_m", ["0,1,1", "1,2,2"], "several height columns"),
        ("t_s,eta_a_mm,eta_b_mm", ["0,1,1", "1,2,2"], "several height columns"),
    ],
)
def test_bad_files(tmp_path: Path, header: str, rows: list[str], match: str) -> None:
    path = _write(tmp_path / "bad.csv", header, rows)
    with pytest.raises(DataFileError, match=match):
        read_series_csv(path)


def test_reads_predict_outputs(tmp_path: Path) -> None:
    """The layouts ``sloshlab predict`` writes: eta [m] plus extras, or per model."""
    one = _write(
        tmp_path / "NL1.csv",
        "t,eta,direction_rad,eta_parabola",
        ["0,0.001,nan,0", "0.002,0.002,1.5,0.0001"],
    )
    s = read_series_csv(one)
    assert s.name == "NL1" and s.eta.tolist() == [0.001, 0.002]
    every = _write(
        tmp_path / "all.csv",
        "t,eta_P1,direction_rad_P1,eta_L1,direction_rad_L1,eta_parabola_L1",
        ["0,0.001,nan,0.003,nan,0", "0.002,0.002,1.0,0.004,1.0,0.001"],
    )
    series = read_predictions(every)
    assert [x.name for x in series] == ["P1", "L1"]
    assert series[1].eta.tolist() == [0.003, 0.004]
    with pytest.raises(DataFileError, match="holds 2 models.*read_predictions"):
        read_series_csv(every)
    assert [x.name for x in read_predictions(one)] == ["NL1"]


def test_missing_file_and_bad_fps(tmp_path: Path) -> None:
    with pytest.raises(DataFileError, match="cannot read"):
        read_series_csv(tmp_path / "nope.csv")
    with pytest.raises(ConfigError, match="fps"):
        read_series_csv(tmp_path / "nope.csv", fps=-1)


def test_series_checks() -> None:
    with pytest.raises(ShapeError, match="equal shape"):
        Series([0.0, 1.0], [1.0])
    with pytest.raises(ShapeError, match=r"eta\[1\] is nan"):
        Series([0.0, 1.0], [1.0, np.nan], "x")
    with pytest.raises(ShapeError, match="strictly increasing"):
        Series([0.0, 0.0], [1.0, 2.0])
    s = Series([0.0, 1.0, 2.0], [-1.0, 0.5, -2.0], "s")
    assert s.magnitude().eta.tolist() == [1.0, 0.5, 2.0]
    assert s.shifted(1.5).t.tolist() == [1.5, 2.5, 3.5]
    assert (s.duration, s.dt) == (2.0, 1.0)


def test_unit_consistency() -> None:
    t = np.arange(0.0, 1.0, 0.01)
    meas = Series(t, 0.02 * np.sin(7 * t) ** 2, "measured")
    model_mm = Series(t, 20.0 * np.sin(7 * t) ** 2, "NL1")  # mm passed as m
    with pytest.raises(ConfigError, match="units look inconsistent.*ratio 1e\\+03"):
        check_unit_consistency(meas, model_mm)
    with pytest.warns(UserWarning, match="units look inconsistent"):
        check_unit_consistency(meas, model_mm, strict=False)
    check_unit_consistency(meas, Series(t, 1.3 * meas.eta, "P1"))  # a model error, fine
    check_unit_consistency(
        meas, Series(t, np.zeros_like(t), "zero")
    )  # flat: no verdict


def test_reads_simulated_reference(matrix_dir: Path) -> None:
    # INDEX.md §4: 273 samples on a non-uniform grid, 0-2.30 s, eta in m
    s = read_series_csv(
        matrix_dir
        / "simulated_reference/TO_arc_0.015eta_lim_4containers_180_deg_eta_sim_c1.csv"
    )
    assert s.t.size == 273 and s.t[-1] == pytest.approx(2.30, abs=0.01)
    assert 0 < s.eta.max() < 0.02  # the planner's limit is 15 mm
