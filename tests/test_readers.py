"""Readers never fail silently (issue 14 item 5).

Every CSV/YAML reader is fed random corruptions of a real file -- NaN, inf, text, wrong
columns, truncated lines, duplicate or decreasing time, zero or non-unit quaternions,
huge values, blank lines, empty files, wrong separators, typos in keys -- and must
answer with a :class:`~sloshlab.errors.SloshlabError` that names the file and the row
(or key), or with exactly what the file says. Never a traceback, never a wrong answer.

The expected answer comes from an independent statement of each format's rules
(``_judge_*`` below: which lines break a rule), not from the code under test.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sloshlab.analysis.series import read_series_csv
from sloshlab.data import thesis_family_files
from sloshlab.errors import SloshlabError
from sloshlab.trajectory.io import read_ee_csv, read_joint_csv

SETTINGS = settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
EE_FILE = next(
    p for p in thesis_family_files() if p.name.startswith("TILTING_tempo_1.4")
)
EE_NAMES = ("t", "x", "y", "z", "qx", "qy", "qz", "qw")
JOINT_NAMES = ("t", "q1", "q2", "q3", "q4", "q5", "q6")
_DIR = Path(tempfile.mkdtemp(prefix="sloshlab-readers-"))
atexit.register(shutil.rmtree, _DIR, ignore_errors=True)


# --------------------------------------------------------------------------- corruptions
def _write(text: str) -> Path:
    path = _DIR / f"f{abs(hash(text)) % 10**12}.csv"
    path.write_text(text)
    return path


@st.composite
def corruptions(
    draw: st.DrawFn,
    n_lines: int,
    n_fields: int,
    t_col: int | None,
    quat_cols: tuple[int, ...],
) -> list[tuple[Any, ...]]:
    """One or two edits of a file of ``n_lines`` lines of ``n_fields`` fields."""
    line = st.integers(0, n_lines - 1)
    field_ = st.integers(0, n_fields - 1)
    kinds = [
        st.tuples(
            st.just("value"),
            line,
            field_,
            st.sampled_from(
                [
                    "nan",
                    "NaN",
                    "inf",
                    "-inf",
                    "abc",
                    "",
                    "1e300",
                    "-1e300",
                    "0x10",
                    "1,5",
                    "--1",
                    "1e",
                ]
            ),
        ),
        st.tuples(st.just("drop_field"), line),
        st.tuples(st.just("extra_field"), line),
        st.tuples(st.just("truncate"), line, st.integers(0, 60)),
        st.tuples(st.just("blank"), line),
        st.tuples(st.just("other_sep"), line, st.sampled_from([",", ";", "\t", " "])),
        st.tuples(st.just("all_sep"), st.sampled_from([",", ";", "\t", " "])),
        st.tuples(st.just("keep_lines"), st.integers(0, 3)),
        st.tuples(st.just("empty")),
    ]
    if t_col is not None:
        kinds += [
            st.tuples(st.just("dup_time"), st.integers(1, n_lines - 1)),
            st.tuples(st.just("back_time"), st.integers(1, n_lines - 1)),
        ]
    if quat_cols:
        kinds += [
            st.tuples(st.just("zero_quat"), line),
            st.tuples(
                st.just("scale_quat"),
                line,
                st.sampled_from([0.5, 0.9, 1.0 + 1e-3, 1.0 + 1e-8, 2.0, -1.0]),
            ),
        ]
    return draw(st.lists(st.one_of(kinds), min_size=1, max_size=2))


def _apply(
    lines: list[str],
    sep: str,
    edits: list[tuple[Any, ...]],
    *,
    t_col: int | None,
    quat_cols: tuple[int, ...],
    first_data: int,
) -> str:
    lines = list(lines)
    for e in edits:
        kind = e[0]
        n = len(lines)
        if n == 0:
            break
        if kind == "value":
            i = first_data + e[1] % max(n - first_data, 1)
            if i < n:
                f = lines[i].split(sep)
                f[e[2] % len(f)] = e[3]
                lines[i] = sep.join(f)
        elif kind == "drop_field":
            i = e[1] % n
            lines[i] = sep.join(lines[i].split(sep)[:-1])
        elif kind == "extra_field":
            i = e[1] % n
            lines[i] = lines[i] + sep + "0"
        elif kind == "truncate":
            i = e[1] % n
            lines[i] = lines[i][: e[2]]
        elif kind == "blank":
            lines.insert(e[1] % n, "")
        elif kind == "other_sep":
            i = e[1] % n
            lines[i] = lines[i].replace(sep, e[2])
        elif kind == "all_sep":
            lines = [ln.replace(sep, e[1]) for ln in lines]
        elif kind == "keep_lines":
            lines = lines[: e[1]]
        elif kind == "empty":
            lines = []
        elif kind in ("dup_time", "back_time") and t_col is not None:
            i = first_data + e[1] % max(n - first_data, 1)
            if first_data < i < n:
                prev, cur = lines[i - 1].split(sep), lines[i].split(sep)
                try:
                    t_prev = float(prev[t_col])
                except (ValueError, IndexError):
                    continue
                if len(cur) <= t_col:
                    continue
                cur[t_col] = repr(t_prev if kind == "dup_time" else t_prev - 0.001)
                lines[i] = sep.join(cur)
        elif kind in ("zero_quat", "scale_quat"):
            i = first_data + e[1] % max(n - first_data, 1)
            if i < n:
                f = lines[i].split(sep)
                if len(f) > max(quat_cols):
                    for c in quat_cols:
                        with contextlib.suppress(ValueError):
                            f[c] = (
                                "0" if kind == "zero_quat" else repr(float(f[c]) * e[2])
                            )
                    lines[i] = sep.join(f)
    return "\n".join(lines) + ("\n" if lines else "")


# --------------------------------------------------------------------------- judges
def _float(text: str) -> float | None:
    """A number as the formats define it: a decimal float literal (Python syntax)."""
    try:
        return float(text)
    except ValueError:
        return None


def _judge_numeric_table(
    text: str,
    n_cols: tuple[int, ...],
    names: tuple[str, ...],
    bounds: dict[int, float],
    t_col: int | None,
    quat_cols: tuple[int, ...],
) -> tuple[set[int], np.ndarray | None, bool]:
    """Lines that break a rule of the lab's CSV layout (and the values if none does).

    Rules: ``;`` or ``,`` separated (the first non-blank line decides); an optional
    header naming the columns; every data row has one of ``n_cols`` fields (all rows
    alike), each a finite number within ``bounds``; time strictly increasing; a unit
    quaternion (|norm - 1| <= 1e-6). Returns (bad line numbers, values, empty-file flag).
    """
    numbered = [
        (i, ln) for i, ln in enumerate(text.splitlines(), start=1) if ln.strip()
    ]
    if not numbered:
        return set(), None, True
    sep = ";" if ";" in numbered[0][1] else ","
    bad: set[int] = set()
    header = None
    header_line = numbered[0][0]
    first = numbered[0][1].split(sep)
    if any(_float(f) is None for f in first):
        header = [h.strip().lower() for h in first]
        numbered = numbered[1:]
        canon = [{"time": "t", "t_s": "t", "time_s": "t"}.get(h, h) for h in header]
        need = names if len(header) == len(names) else names[1:]
        if len(header) not in n_cols or any(n not in canon for n in need):
            bad.add(header_line)
    if not numbered:
        return bad | {0}, None, False
    width = len(numbered[0][1].split(sep))
    rows: list[list[float]] = []
    for i, ln in numbered:
        f = ln.split(sep)
        if len(f) not in n_cols or len(f) != width:
            bad.add(i)
            rows.append([])
            continue
        vals = [_float(x) for x in f]
        if any(v is None or not math.isfinite(v) for v in vals):
            bad.add(i)
        rows.append([math.nan if v is None else v for v in vals])
    if header is not None and len(header) != width:
        bad.add(header_line)
    if bad:
        return bad, None, False
    values = np.array(rows)
    if header is not None:
        canon = [{"time": "t", "t_s": "t", "time_s": "t"}.get(h, h) for h in header]
        need = names if width == len(names) else names[1:]
        values = values[:, [canon.index(n) for n in need]]
    off = 0 if values.shape[1] == len(names) else 1
    lines = [i for i, _ in numbered]
    for c, bound in bounds.items():
        for r in np.flatnonzero(np.abs(values[:, c - off]) > bound):
            bad.add(lines[r])
    if t_col is not None and values.shape[1] == len(names):
        for r in np.flatnonzero(~(np.diff(values[:, t_col]) > 0)):
            bad.update({lines[r], lines[r + 1]})
    if quat_cols:
        with np.errstate(over="ignore"):
            norm = np.linalg.norm(values[:, list(quat_cols)], axis=1)
        for r in np.flatnonzero(np.abs(norm - 1.0) > 1e-6):
            bad.add(lines[r])
    return bad, (None if bad else values), False


def _assert_names_a_bad_line(
    err: SloshlabError, path: Path, bad: set[int], empty: bool
) -> None:
    msg = str(err)
    assert str(path) in msg, msg
    if empty:
        assert "empty" in msg or "no data rows" in msg or "too few data rows" in msg, (
            msg
        )
        return
    named = {int(x) for x in re.findall(r"\b(?:row|line) (\d+)", msg)}
    if 0 in bad and not named:  # no data row at all
        assert "no data rows" in msg or "too few data rows" in msg, msg
        return
    assert named & bad, f"{msg!r} names {named}, expected one of {sorted(bad)}"


# --------------------------------------------------------------------------- EE CSV
_EE_LINES = EE_FILE.read_text().splitlines()[495:503]  # the motion starts at 1.002 s


@SETTINGS
@given(headed=st.booleans(), edits=corruptions(len(_EE_LINES) + 1, 8, 0, (4, 5, 6, 7)))
def test_ee_csv_reader(headed: bool, edits: list[tuple[Any, ...]]) -> None:
    sep = "," if headed else ";"
    lines = [ln.replace(";", sep) for ln in _EE_LINES]
    if headed:
        lines = [",".join(EE_NAMES), *lines]
    text = _apply(
        lines, sep, edits, t_col=0, quat_cols=(4, 5, 6, 7), first_data=int(headed)
    )
    path = _write(text)
    bad, values, empty = _judge_numeric_table(
        text, (8,), EE_NAMES, {1: 100, 2: 100, 3: 100, 0: 1e6}, 0, (4, 5, 6, 7)
    )
    if empty or bad:
        with pytest.raises(SloshlabError) as info:
            read_ee_csv(path)
        _assert_names_a_bad_line(info.value, path, bad, empty)
        return
    ee = read_ee_csv(path)
    assert values is not None
    np.testing.assert_array_equal(ee.t, values[:, 0])
    np.testing.assert_array_equal(ee.pose[:, :3], values[:, 1:4])
    quat = values[:, 4:8] / np.linalg.norm(values[:, 4:8], axis=1, keepdims=True)
    np.testing.assert_allclose(ee.pose[:, 3:], quat, rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- joint CSV
def _joint_lines(matrix_dir: Path) -> list[str]:
    f = (
        matrix_dir
        / "motions"
        / "thesis_families"
        / "joint"
        / "joints_TILTING_tempo_1.4[s]_angolo_0.5236[rad].csv"
    )
    return f.read_text().splitlines()[500:508]


@SETTINGS
@given(layout=st.sampled_from(["q", "tq", "headed_q", "headed_tq"]), data=st.data())
def test_joint_csv_reader(matrix_dir: Path, layout: str, data: st.DataObject) -> None:
    rows = [ln.split(",") for ln in _joint_lines(matrix_dir)]
    with_t = "t" in layout.split("_")[-1]
    if with_t:
        rows = [[repr(0.002 * k), *r] for k, r in enumerate(rows)]
    lines = [",".join(r) for r in rows]
    if layout.startswith("headed"):
        lines = [",".join(JOINT_NAMES if with_t else JOINT_NAMES[1:]), *lines]
    n = len(rows[0])
    edits = data.draw(corruptions(len(lines), n, 0 if with_t else None, ()))
    text = _apply(
        lines,
        ",",
        edits,
        t_col=0 if with_t else None,
        quat_cols=(),
        first_data=int(layout.startswith("headed")),
    )
    path = _write(text)
    bad, values, empty = _judge_numeric_table(
        text,
        (6, 7),
        JOINT_NAMES,
        {c: (1e6 if c == 0 else 100.0) for c in range(7)},
        0,
        (),
    )
    if values is not None and values.shape[1] == 6:  # bounds of a 6-column file: angles
        pass
    if empty or bad:
        with pytest.raises(SloshlabError) as info:
            read_joint_csv(path)
        _assert_names_a_bad_line(info.value, path, bad, empty)
        return
    jt = read_joint_csv(path)
    assert values is not None
    if values.shape[1] == 7:
        np.testing.assert_array_equal(jt.t, values[:, 0])
        np.testing.assert_array_equal(jt.q, values[:, 1:])
    else:
        np.testing.assert_allclose(
            jt.t, np.arange(values.shape[0]) * 0.002, rtol=0, atol=1e-15
        )
        np.testing.assert_array_equal(jt.q, values)


# --------------------------------------------------------------------------- measured series
def _series_lines(matrix_dir: Path) -> list[str]:
    f = (
        matrix_dir
        / "measured"
        / "video_sloshing_2024"
        / "RD_2D_0.3m_6.3s_720deg_eta.csv"
    )
    lines = f.read_text().splitlines()
    return [lines[0], *lines[300:308]]


def _judge_series(
    text: str,
) -> tuple[set[int], np.ndarray | None, np.ndarray | None, bool]:
    """The measured-series layout: a ``,`` header; the time from the first of the columns
    ``t_frame_over_60_s, t_s, time_s, t, time``, else ``frame / 60`` (the lab cameras'
    nominal rate); the height from ``eta_mm`` [mm] or ``eta_m`` / ``eta`` [m] (SI when the
    name carries no unit); every row as many fields as the header; times finite and
    strictly increasing; heights finite with |eta| <= 0.2 m (an empty or NaN cell is a
    missing value); the other columns are not read."""
    rows = [
        (i, ln.split(","))
        for i, ln in enumerate(text.splitlines(), start=1)
        if ln.strip() and any(c.strip() for c in ln.split(","))
    ]
    if len(rows) < 3:
        return set(), None, None, True
    header = [h.strip().lower() for h in rows[0][1]]
    tc = next(
        (
            header.index(c)
            for c in ("t_frame_over_60_s", "t_s", "time_s", "t", "time")
            if c in header
        ),
        None,
    )
    t_scale = 1.0
    if tc is None and "frame" in header:
        tc, t_scale = header.index("frame"), 1.0 / 60.0
    heights = [
        (header.index(c), k)
        for c, k in (("eta_mm", 1e-3), ("eta_m", 1.0), ("eta", 1.0))
        if c in header
    ]
    if (
        tc is None
        or len(heights) != 1
        or any(
            h.startswith("eta") for h in header if h not in ("eta_mm", "eta_m", "eta")
        )
    ):
        return {rows[0][0]}, None, None, False
    ec, e_scale = heights[0]
    bad: set[int] = set()
    t, eta, lines = [], [], []
    for i, f in rows[1:]:
        if len(f) != len(header):
            bad.add(i)
            continue
        tv = _float(f[tc].strip()) if f[tc].strip() else None
        if tv is None or not math.isfinite(tv) or abs(tv * t_scale) > 1e6:
            bad.add(i)
        cell = f[ec].strip()
        ev = math.nan if cell == "" or cell.lower() == "nan" else _float(cell)
        if ev is None or math.isinf(ev) or abs(ev * e_scale) > 0.2:
            bad.add(i)
        t.append(tv * t_scale if tv is not None else math.nan)
        eta.append(ev * e_scale if ev is not None else math.nan)
        lines.append(i)
    t_arr, e_arr = np.array(t), np.array(eta)
    with np.errstate(invalid="ignore"):
        back = np.flatnonzero(np.diff(t_arr) <= 0)  # between two readable times
    for r in back:
        bad.update({lines[r], lines[r + 1]})
    if bad:
        return bad, None, None, False
    return bad, t_arr, e_arr, False


@SETTINGS
@given(data=st.data())
def test_measured_series_reader(matrix_dir: Path, data: st.DataObject) -> None:
    lines = _series_lines(matrix_dir)
    edits = data.draw(corruptions(len(lines), 4, 2, ()))
    text = _apply(lines, ",", edits, t_col=2, quat_cols=(), first_data=1)
    path = _write(text)
    bad, t, eta, empty = _judge_series(text)
    if not (empty or bad) and np.isnan(eta).any():
        with pytest.raises(SloshlabError) as info:
            read_series_csv(path, repair=False)  # a missing value is refused ...
        assert str(path) in str(info.value) and "missing or NaN" in str(info.value)
        try:  # ... or interpolated, and said so
            s = read_series_csv(path)
        except SloshlabError as err:
            assert str(path) in str(err)
            return
        assert s.repair is not None and s.repair.changed
        keep = ~np.isnan(eta)
        on_grid = np.isin(s.t, t[keep])
        np.testing.assert_allclose(
            s.eta[on_grid], eta[keep][np.isin(t[keep], s.t)], rtol=1e-15, atol=0
        )
        return
    if empty or bad:
        with pytest.raises(SloshlabError) as info:
            read_series_csv(path, repair=False)
        _assert_names_a_bad_line(info.value, path, bad, empty)
        return
    s = read_series_csv(path, repair=False)
    np.testing.assert_allclose(s.t, t, rtol=1e-15, atol=0)
    np.testing.assert_allclose(s.eta, eta, rtol=1e-15, atol=0)


# --------------------------------------------------------------------------- YAML files
_NAN = float("nan")
_BAD_VALUES = [
    _NAN,
    float("inf"),
    -1.0,
    0.0,
    1e300,
    1.5,
    49.0,
    "abc",
    True,
    None,
    [1, 2],
    {},
]


def _setup_doc() -> dict[str, Any]:
    return {
        "marker": {"dictionary": "DICT_6X6_250", "id": 0, "size_m": 0.039},
        "container": {
            "radius_m": 0.049,
            "fill_height_m": 0.078,
            "bottom_center_in_marker_m": [0.0, -0.02, 0.1],
            "axis_in_marker": [0, 1, 0],
        },
        "cameras": {
            "left": {
                "video": "left.mp4",
                "intrinsics": "left.yaml",
                "crop": [10, 20, 300, 400],
            },
            "right": {"video": "right.mp4", "intrinsics": "right.yaml"},
        },
        "rest_frames": 20,
        "sync": {"offset_s": 0.25, "min_zscore": 10, "max_offset_s": 2.0},
    }


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_int(v: Any) -> bool:
    """A count or an id: a whole number a 32-bit int holds."""
    return _is_num(v) and v == int(v) and abs(v) <= 2**31


#: key path -> rule (True when the value is valid) and how the result shows it
_SETUP_RULES: dict[str, tuple[Any, Any]] = {
    "marker.id": (lambda v: _is_int(v) and v >= 0, lambda s: s.marker_id),
    "marker.size_m": (lambda v: _is_num(v) and v > 0, lambda s: s.marker_size),
    "container.radius_m": (
        lambda v: _is_num(v) and 0.005 <= v <= 1.0,
        lambda s: s.container.radius,
    ),
    "container.fill_height_m": (
        lambda v: _is_num(v) and 0.002 <= v <= 2.0,
        lambda s: s.container.fill_height,
    ),
    "rest_frames": (lambda v: _is_int(v) and v >= 1, lambda s: s.rest_frames),
    "sync.offset_s": (lambda v: v is None or _is_num(v), lambda s: s.sync_offset),
    "sync.min_zscore": (lambda v: _is_num(v), lambda s: s.min_zscore),
    "sync.max_offset_s": (
        lambda v: v is None or (_is_num(v) and v > 0),
        lambda s: s.max_offset,
    ),
}


def _set(doc: dict[str, Any], key: str, value: Any) -> None:
    *head, last = key.split(".")
    d = doc
    for k in head:
        d = d[k]
    d[last] = value


@SETTINGS
@given(
    key=st.sampled_from(sorted(_SETUP_RULES)),
    value=st.sampled_from(_BAD_VALUES),
    typo=st.booleans(),
)
def test_vision_setup_reader(tmp_path: Path, key: str, value: Any, typo: bool) -> None:
    yaml = pytest.importorskip("yaml")
    from sloshlab.vision.measure import read_setup

    folder = tmp_path / f"{abs(hash((key, repr(value), typo)))}"
    folder.mkdir(exist_ok=True)
    for name in ("left.mp4", "right.mp4", "left.yaml", "right.yaml"):
        (folder / name).write_text(name)
    doc = _setup_doc()
    _set(doc, key, value)
    if typo:
        doc["sync"]["min_zscroe"] = 3
    path = folder / "setup.yaml"
    path.write_text(yaml.safe_dump(doc))
    valid, shown = _SETUP_RULES[key]
    if typo or not valid(value):
        with pytest.raises(SloshlabError) as info:
            read_setup(path)
        msg = str(info.value)
        assert str(path) in msg
        assert ("min_zscroe" in msg) if typo else (key in msg), msg
        return
    setup = read_setup(path)
    expected = max(3, value) if key == "rest_frames" else value
    assert shown(setup) == expected


_CAMPAIGN_RULES: dict[str, Any] = {
    "container.radius_m": lambda v: _is_num(v) and 0.005 <= v <= 1.0,
    "container.fill_height_m": lambda v: _is_num(v) and 0.002 <= v <= 2.0,
    "safety_factor": lambda v: _is_num(v) and v > 0,
    "move_duration_s": lambda v: _is_num(v) and v > 0,
    "settle_s": lambda v: _is_num(v) and v >= 0,
}


@SETTINGS
@given(
    key=st.sampled_from(sorted(_CAMPAIGN_RULES)),
    value=st.sampled_from(_BAD_VALUES),
    typo=st.booleans(),
)
def test_campaign_reader(tmp_path: Path, key: str, value: Any, typo: bool) -> None:
    yaml = pytest.importorskip("yaml")
    from sloshlab.campaign.spec import load_campaign

    base = (
        Path(__file__).resolve().parents[1] / "examples" / "campaigns" / "chapter4.yaml"
    )
    doc = yaml.safe_load(base.read_text())
    _set(doc, key, value)
    if typo:
        doc["container"]["fill_hieght_m"] = 0.08
    path = tmp_path / f"c{abs(hash((key, repr(value), typo)))}.yaml"
    path.write_text(yaml.safe_dump(doc))
    try:
        camp, _ = load_campaign(path)
    except SloshlabError as err:
        msg = str(err)
        assert str(path) in msg, msg
        if typo:
            assert "fill_hieght_m" in msg, msg
        else:
            assert key in msg, msg
        # a refused value is one no rule could accept as written
        if not typo:
            assert not (
                _is_num(value)
                and key.startswith("container")
                and _CAMPAIGN_RULES[key](value)
            ), msg
        return
    assert not typo and _CAMPAIGN_RULES[key](value), f"{key} = {value!r} was accepted"
    attr = {
        "container.radius_m": "radius",
        "container.fill_height_m": "fill_height",
        "safety_factor": "safety_factor",
        "move_duration_s": "move_duration",
        "settle_s": "settle",
    }[key]
    assert getattr(camp, attr) == value
