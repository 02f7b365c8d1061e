"""``sloshlab compare`` and ``sloshlab validate`` end to end on the lab data."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from sloshlab.analysis import Series, read_series_csv, write_series_csv
from sloshlab.analysis.report import SUMMARY_COLUMNS
from sloshlab.campaign.validation import find_pairs, motion_span_from_ee_csv, validate
from sloshlab.cli.main import main
from sloshlab.errors import ConfigError, DataFileError

MEAS = "measured/video_sloshing_2024/RD_3D_0.3m_6.3s_720deg_eta.csv"


@pytest.fixture
def predicted(matrix_dir: Path, tmp_path: Path) -> list[Path]:
    """Two model CSVs cut from the measurement at a known shift of 7 s (SI)."""
    meas = read_series_csv(matrix_dir / MEAS)
    t = np.arange(0.0, 9.0, 0.002)
    base = np.interp(t + 7.0, meas.t, np.abs(meas.eta))
    return [
        write_series_csv(tmp_path / "NL1.csv", Series(t, base)),
        write_series_csv(tmp_path / "P2.csv", Series(t, 0.9 * base)),
    ]


def test_compare_command(
    matrix_dir: Path,
    predicted: list[Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "report"
    rc = main(
        [
            "compare",
            "--measured",
            str(matrix_dir / MEAS),
            "--predicted",
            *map(str, predicted),
            "-o",
            str(out),
            "--motion",
            "1.0",
            "7.3",
        ]
    )
    assert rc == 0
    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == SUMMARY_COLUMNS
    assert [r["model"] for r in rows] == ["NL1", "P2"]
    for r in rows:
        assert float(r["shift_s"]) == pytest.approx(7.0, abs=1e-3)
    assert float(rows[1]["E_pct"]) == pytest.approx(-10.0, abs=0.3)
    assert (out / "figures/RD_3D_0.3m_6.3s_720deg.png").is_file()
    assert (out / "report.html").is_file() and (out / "report.md").is_file()
    assert "report:" in capsys.readouterr().out
    # the thesis peak method and a manual shift
    assert (
        main(
            [
                "compare",
                "--measured",
                str(matrix_dir / MEAS),
                "--predicted",
                str(predicted[0]),
                "-o",
                str(tmp_path / "p"),
                "--method",
                "peak",
                "--delta-frames",
                "1",
                "--no-figures",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "compare",
                "--measured",
                str(matrix_dir / MEAS),
                "--predicted",
                str(predicted[0]),
                "-o",
                str(tmp_path / "m"),
                "--shift",
                "7.0",
                "--no-figures",
            ]
        )
        == 0
    )
    with (tmp_path / "m/summary.csv").open() as fh:
        assert next(csv.DictReader(fh))["shift_s"] == "7.0000"


def test_compare_command_bad_input(
    matrix_dir: Path,
    predicted: list[Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    meas = str(matrix_dir / MEAS)
    # a model written in mm under an eta_m header
    t = np.arange(0.0, 9.0, 0.002)
    bad = tmp_path / "L1.csv"
    np.savetxt(
        bad,
        np.column_stack([t, 20.0 * np.sin(19 * t) ** 2]),
        delimiter=",",
        header="t_s,eta_m",
        comments="",
    )
    assert (
        main(
            [
                "compare",
                "--measured",
                meas,
                "--predicted",
                str(bad),
                "-o",
                str(tmp_path / "x"),
            ]
        )
        == 1
    )
    assert "are the values in mm but labelled m" in capsys.readouterr().err
    # a model in mm correctly labelled but 1000x too small in m (mm/m mix-up upstream)
    small = tmp_path / "L2.csv"
    np.savetxt(
        small,
        np.column_stack([t, 2e-5 * np.sin(19 * t) ** 2]),
        delimiter=",",
        header="t_s,eta_m",
        comments="",
    )
    assert (
        main(
            [
                "compare",
                "--measured",
                meas,
                "--predicted",
                str(small),
                "-o",
                str(tmp_path / "x"),
            ]
        )
        == 1
    )
    assert "units look inconsistent" in capsys.readouterr().err
    assert (
        main(
            [
                "compare",
                "--measured",
                meas,
                "--predicted",
                str(predicted[0]),
                "-o",
                str(tmp_path / "x"),
                "--method",
                "manual",
            ]
        )
        == 1
    )
    assert "needs --shift" in capsys.readouterr().err
    assert (
        main(
            [
                "compare",
                "--measured",
                meas,
                "--predicted",
                str(predicted[0]),
                "-o",
                str(tmp_path / "x"),
                "--shift",
                "500",
            ]
        )
        == 1
    )
    assert "do not overlap" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["compare", "--help"])
    assert exc.value.code == 0
    assert "camera time = model time + s" in capsys.readouterr().out


def test_find_pairs_and_motion_span(matrix_dir: Path) -> None:
    pairs = find_pairs(matrix_dir)
    assert len(pairs) == 18  # INDEX.md §1: 18 measured series, each with an EE CSV
    assert all(p.ee.name == f"{p.name}.csv" for p in pairs)
    assert [p.name for p in find_pairs(matrix_dir, patterns=["TRD_2D*"])] == [
        "TRD_2D_0.3m_2.2s_270deg",
        "TRD_2D_0.3m_2.4s_270deg",
        "TRD_2D_0.3m_2.6s_270deg",
    ]
    # INDEX.md §6: 1 s idle, then Te of motion (Te = 5 s for LE_2D_0m_5s)
    start, end = motion_span_from_ee_csv(
        matrix_dir / "motions/validation_2024/ee/LE_2D_0m_5s_900deg.csv"
    )
    assert start == pytest.approx(1.0, abs=0.0021)
    assert end - start == pytest.approx(5.0, abs=0.0041)
    with pytest.raises(DataFileError, match="does not exist"):
        find_pairs(matrix_dir / "nope")
    with pytest.raises(DataFileError, match="no measured series"):
        find_pairs(matrix_dir / "calibration")


def test_validate_errors(matrix_dir: Path) -> None:
    with pytest.raises(ConfigError, match="unknown model"):
        validate(matrix_dir, models=["NOPE"], progress=False)
    with pytest.raises(DataFileError, match="no measured series with a matching"):
        validate(matrix_dir, models=["L2"], patterns=["XYZ*"], progress=False)


#: Median |E%| per family and model on the lab's 18 series (sloshlab validate defaults:
#: theory omega and zeta, xcorr alignment, window 1.5 Te), issue 11 / docs/notes/issue-11.md.
FAMILY_MEDIANS = {
    ("Lemniscate", "NL2"): 4.04,
    ("RotDec", "NL2"): 21.90,
    ("TranslRotDec", "NL2"): 4.28,
    ("Lemniscate", "NL1"): 8.21,
    ("RotDec", "NL1"): 18.66,
    ("TranslRotDec", "NL1"): 5.79,
    ("Lemniscate", "P2"): 28.61,
    ("RotDec", "P2"): 2.59,
    ("TranslRotDec", "P2"): 18.84,
    ("Lemniscate", "L2"): 27.44,
    ("RotDec", "L2"): 2.46,
    ("TranslRotDec", "L2"): 16.96,
    ("Lemniscate", "multimode"): 18.16,
    ("RotDec", "multimode"): 7.68,
    ("TranslRotDec", "multimode"): 9.39,
    ("all", "NL2"): 6.83,
    ("all", "P2"): 17.98,
    ("all", "multimode"): 9.87,
}


@pytest.mark.slow
def test_validate_command_on_the_real_dataset(
    matrix_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Every model on every measured motion (about 15 s on 2 cores)."""
    import sloshlab.sloshing as sloshing

    out = tmp_path / "val"
    rc = main(["validate", str(matrix_dir), "-o", str(out)])
    captured = capsys.readouterr()
    assert "validate" in captured.err  # the tqdm progress bar
    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == [*SUMMARY_COLUMNS, "motion", "family"]
    md = (out / "report.md").read_text()
    # every model must give a prediction on every measured motion (issue 11 item 5)
    assert "  failed: " not in captured.err
    assert rc == 0
    assert len(rows) == 18 * len(sloshing.MODEL_NAMES)
    assert "## Not compared" not in md
    assert "## Per family and model" in md
    # per-family medians pinned as measured on 2026-12-17 (issue 11 table), +-0.3 pp
    with (out / "families.csv").open() as fh:
        fam = {(r["family"], r["model"]): r for r in csv.DictReader(fh)}
    for (family, model), median in FAMILY_MEDIANS.items():
        got = float(fam[(family, model)]["median_abs_E_pct"])
        assert got == pytest.approx(median, abs=0.3), (family, model, got)
    assert int(fam[("all", "NL2")]["n"]) == 18
    assert len(list((out / "figures").glob("*.png"))) == 18
    for family in ("Lemniscate", "RotDec", "TranslRotDec"):
        assert f"### {family} trajectories" in md
    # the real measurements are aligned convincingly and the errors are of the size the
    # thesis reports (|E%| up to ~40 % for these families, §4.4.3)
    l2 = [r for r in rows if r["model"] == "L2"]
    assert len(l2) == 18
    assert all(abs(float(r["E_pct"])) < 60 for r in l2)
    assert all(0.5 < float(r["E_mm"]) < 10 for r in l2)
    with (out / "metrics.csv").open() as fh:
        corr = [float(r["corr"]) for r in csv.DictReader(fh) if r["model"] == "L2"]
    assert min(corr) > 0.7


def test_validate_subset_with_common_alignment(matrix_dir: Path) -> None:
    res = validate(
        matrix_dir,
        models=["L2", "NL2"],
        patterns=["TRD_2D_0.3m_2.[24]*"],
        align_on="L2",
        progress=False,
    )
    assert [c.name for c in res.comparisons] == [
        "TRD_2D_0.3m_2.2s_270deg",
        "TRD_2D_0.3m_2.4s_270deg",
    ]
    assert res.failures == ()
    for c in res.comparisons:
        assert c.method == "xcorr on L2"
        s_l2, s_nl2 = (r.alignment.shift for r in c.results)
        assert s_l2 == s_nl2
        assert c.motion is not None and c.motion[1] - c.motion[0] == pytest.approx(
            float(c.name.split("_")[3].removesuffix("s")), abs=0.005
        )


def test_validate_command_bad_dataset(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", str(tmp_path / "none"), "-o", str(tmp_path / "o")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_imports_stay_light() -> None:
    """Registering the commands imports no numpy; the analysis package no extras."""
    import subprocess
    import sys

    code = (
        "import sys, sloshlab.cli.cmd_compare, sloshlab.cli.cmd_validate\n"
        "assert 'numpy' not in sys.modules, 'register() must stay light'\n"
        "import sloshlab.analysis, sloshlab.analysis.report, sloshlab.campaign.validation\n"
        "bad = [m for m in ('matplotlib', 'tqdm', 'sloshlab.sloshing') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_validate_peak_applies_the_lab_offsets(matrix_dir: Path) -> None:
    from sloshlab.analysis import align_peak
    from sloshlab.campaign.validation import LAB_DELTA_FRAMES

    res = validate(
        matrix_dir,
        models=["L1"],
        patterns=["TRD_2D_0.3m_2.[24]*"],
        method="peak",
        progress=False,
    )
    for c in res.comparisons:
        (r,) = c.results
        plain = align_peak(c.measured, r.model).shift
        delta = LAB_DELTA_FRAMES.get(c.name, 0)
        # the stored clock is rounded to 1 us, so a frame is 1/60 s only to ~1e-6 s
        assert r.alignment.shift == pytest.approx(plain + delta / 60.0, abs=1e-5)
    assert LAB_DELTA_FRAMES["TRD_2D_0.3m_2.2s_270deg"] == -5  # antisloshing.md §1.6


def test_predict_then_compare(matrix_dir: Path, tmp_path: Path) -> None:
    """The real pipeline: ``sloshlab predict --model all`` output into ``compare``."""
    ee = matrix_dir / "motions/validation_2024/ee/TRD_2D_0.3m_2.2s_270deg.csv"
    eta = matrix_dir / "measured/video_sloshing_2024/TRD_2D_0.3m_2.2s_270deg_eta.csv"
    pred = tmp_path / "all.csv"
    assert (
        main(["predict", "--model", "all", str(ee), "-o", str(pred), "--extend", "2.2"])
        == 0
    )
    single = tmp_path / "NL1.csv"
    assert (
        main(
            ["predict", "--model", "NL1", str(ee), "-o", str(single), "--extend", "2.2"]
        )
        == 0
    )
    out = tmp_path / "rep"
    # the same model twice (NL1 in both files) is refused by name
    assert (
        main(
            [
                "compare",
                "--measured",
                str(eta),
                "--predicted",
                str(pred),
                str(single),
                "-o",
                str(out),
                "--no-figures",
            ]
        )
        == 1
    )
    assert (
        main(
            [
                "compare",
                "--measured",
                str(eta),
                "--predicted",
                str(pred),
                "-o",
                str(out),
                "--motion",
                "1.0",
                "3.2",
            ]
        )
        == 0
    )
    import sloshlab.sloshing as sloshing

    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [r["model"] for r in rows] == list(sloshing.MODEL_NAMES)
    # all models see the same experiment clock: their shifts agree within 0.1 s
    shifts = [float(r["shift_s"]) for r in rows]
    assert max(shifts) - min(shifts) < 0.1


def test_compare_shift_with_another_method_is_an_error(
    matrix_dir: Path,
    predicted: list[Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    for method in ("peak", "xcorr"):
        rc = main(
            [
                "compare",
                "--measured",
                str(matrix_dir / MEAS),
                "--predicted",
                str(predicted[0]),
                "-o",
                str(tmp_path / "x"),
                "--method",
                method,
                "--shift",
                "7.0",
                "--no-figures",
            ]
        )
        assert rc == 1
        assert f"cannot be combined with --method {method}" in capsys.readouterr().err
    rc = main(
        [
            "compare",
            "--measured",
            str(matrix_dir / MEAS),
            "--predicted",
            str(predicted[0]),
            "-o",
            str(tmp_path / "m"),
            "--method",
            "manual",
            "--shift",
            "7.0",
            "--no-figures",
        ]
    )
    assert rc == 0


def test_compare_propagates_a_measure_csv_eta_u(
    matrix_dir: Path,
    predicted: list[Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A ``sloshlab measure`` CSV (eta_u, flags; an outlier frame written as nan)."""
    meas = read_series_csv(matrix_dir / MEAS)
    u = np.full(meas.t.size, 4e-4)
    eta = meas.eta.copy()
    k_out = int(np.argmax(np.abs(eta)))
    f = tmp_path / "measured.csv"
    with f.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            ["t", "eta", "eta_u", "peak_x", "peak_y", "peak_z", "confidence", "flags"]
        )
        for i in range(meas.t.size):
            bad = i == k_out
            w.writerow(
                [
                    f"{meas.t[i]:.6f}",
                    "nan" if bad else f"{eta[i]:.6f}",
                    "nan" if bad else f"{u[i]:.6f}",
                    0,
                    0,
                    0,
                    1,
                    "spike" if bad else "",
                ]
            )
    out = tmp_path / "rep"
    rc = main(
        [
            "compare",
            "--measured",
            str(f),
            "--predicted",
            *map(str, predicted),
            "-o",
            str(out),
            "--no-figures",
        ]
    )
    assert rc == 0
    printed = capsys.readouterr().out
    assert "E_mm = " in printed and " ± 0.40" in printed
    with (out / "summary.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[: len(SUMMARY_COLUMNS)] == list(SUMMARY_COLUMNS)
    assert float(rows[0]["E_mm_u"]) == pytest.approx(0.4, abs=1e-3)
    assert float(rows[0]["E_pct_u"]) > 0
    # the outlier frame was the series' largest: the measured peak is not taken from it
    assert float(
        next(csv.DictReader((out / "metrics.csv").open()))["peak_measured_mm"]
    ) < (abs(eta[k_out]) * 1e3 - 0.01)
