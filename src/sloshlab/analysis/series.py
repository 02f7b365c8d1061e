"""Sloshing-height time series: reading, checking and explicit repair.

A :class:`Series` is a pair of arrays ``t`` [s] and ``eta`` [m] (SI inside), with a
name and, when the data had holes, a :class:`Repair` record saying exactly what was
changed. Files in mm or m are converted at this edge, by the unit in the column name.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, DataFileError, ShapeError
from sloshlab.tables import read_table, write_table

__all__ = [
    "MAX_PLAUSIBLE_ETA",
    "UNIT_RATIO_LIMIT",
    "Repair",
    "Series",
    "check_unit_consistency",
    "read_predictions",
    "read_series_csv",
    "repair_gaps",
    "write_series_csv",
]

#: Largest plausible sloshing height [m]. The lab containers hold 49-80 mm of liquid
#: in a 35-49 mm radius; a free-surface peak above 0.2 m means a unit mistake (mm
#: read as m).
MAX_PLAUSIBLE_ETA = 0.2
#: Largest plausible |time| of a series [s] (11.6 days).
MAX_PLAUSIBLE_TIME = 1e6
#: Peak ratio between two series above which they are taken to be in different units.
#: A mm/m mix-up gives a ratio of 1000; real model errors stay far below 200.
UNIT_RATIO_LIMIT = 200.0
#: Time columns recognised in CSV headers, in order of preference.
_TIME_COLUMNS = ("t_frame_over_60_s", "t_s", "time_s", "t", "time")
#: Scale from the unit suffix of an eta column to metres.
_UNIT_SCALE = {"mm": 1e-3, "m": 1.0}
#: Height columns recognised by name, with their scale to metres. ``eta`` without a unit
#: is SI, the house rule and what ``sloshlab predict`` writes.
_EXACT_HEIGHT = {"eta_mm": 1e-3, "eta_m": 1.0, "eta": 1.0, "eta_sim_m": 1.0}


@dataclass(frozen=True, slots=True)
class Repair:
    """What :func:`repair_gaps` changed in a series.

    Attributes
    ----------
    filled : tuple of (float, float, int)
        Interpolated holes as ``(t_first, t_last, n_samples)`` [s]; a hole is a run of
        NaN values or of missing frames.
    inserted : int
        Samples added on the regular clock where frames were missing.
    trimmed_head, trimmed_tail : int
        NaN samples dropped at the start and at the end.
    """

    filled: tuple[tuple[float, float, int], ...] = ()
    inserted: int = 0
    trimmed_head: int = 0
    trimmed_tail: int = 0

    @property
    def n_interpolated(self) -> int:
        """Number of samples whose value was interpolated."""
        return sum(n for _, _, n in self.filled)

    @property
    def changed(self) -> bool:
        """True if anything was repaired."""
        return bool(self.filled or self.trimmed_head or self.trimmed_tail)

    def describe(self) -> str:
        """One line saying what was repaired (empty if nothing)."""
        parts = []
        if self.filled:
            holes = ", ".join(f"{a:.3f}-{b:.3f} s ({n})" for a, b, n in self.filled)
            parts.append(
                f"interpolated {self.n_interpolated} sample(s) linearly in "
                f"{len(self.filled)} hole(s): {holes}"
            )
        if self.inserted:
            parts.append(f"{self.inserted} missing frame(s) re-inserted on the clock")
        if self.trimmed_head or self.trimmed_tail:
            parts.append(
                f"dropped {self.trimmed_head} leading and {self.trimmed_tail} trailing "
                "NaN sample(s)"
            )
        return "; ".join(parts)


@dataclass(frozen=True, slots=True)
class Series:
    """A sloshing-height time series.

    Parameters
    ----------
    t : array-like, shape (n,)
        Sample times [s], strictly increasing.
    eta : array-like, shape (n,)
        Sloshing height [m] (signed or magnitude, as measured or predicted).
    name : str, optional
        Label (a model name such as ``"NL1"``, or ``"measured"``).
    source : str, optional
        Where it came from (a file path), for messages.
    repair : Repair or None, optional
        What was repaired when it was read, if anything.

    Raises
    ------
    ShapeError
        If the arrays are not 1-D of equal length >= 2, contain NaN or infinity, or
        ``t`` is not strictly increasing.
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    name: str = ""
    source: str = ""
    repair: Repair | None = field(default=None)

    def __post_init__(self) -> None:
        label = self.name or self.source or "series"
        t, eta = _check_pair(self.t, self.eta, label)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "eta", eta)

    @property
    def duration(self) -> float:
        """Time span ``t[-1] - t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def dt(self) -> float:
        """Median sampling step [s]."""
        return float(np.median(np.diff(self.t)))

    def shifted(self, shift: float) -> Series:
        """Return the series with ``shift`` [s] added to its times."""
        return Series(self.t + shift, self.eta, self.name, self.source, self.repair)

    def magnitude(self) -> Series:
        """Return the series of ``|eta|`` (the lab's scripts compare magnitudes)."""
        return Series(self.t, np.abs(self.eta), self.name, self.source, self.repair)


def _check_pair(
    t: npt.ArrayLike, eta: npt.ArrayLike, label: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    t_arr = np.asarray(t, dtype=np.float64)
    e_arr = np.asarray(eta, dtype=np.float64)
    if t_arr.ndim != 1 or e_arr.shape != t_arr.shape or t_arr.size < 2:
        msg = (
            f"Expected {label} as t and eta of equal shape (n,) with n >= 2, "
            f"got shapes {t_arr.shape} and {e_arr.shape}"
        )
        raise ShapeError(msg)
    for name, arr in (("t", t_arr), ("eta", e_arr)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            i = int(bad[0])
            msg = (
                f"{label}: {name}[{i}] is {arr[i]} ({bad.size} non-finite sample(s)); "
                "repair the series first (sloshlab.analysis.repair_gaps)"
            )
            raise ShapeError(msg)
    steps = np.diff(t_arr)
    if (steps <= 0).any():
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        msg = (
            f"{label}: t must be strictly increasing, but t[{i}] = {t_arr[i]:.6f} s "
            f"follows t[{i - 1}] = {t_arr[i - 1]:.6f} s"
        )
        raise ShapeError(msg)
    return t_arr, e_arr


def repair_gaps(
    t: npt.ArrayLike,
    eta: npt.ArrayLike,
    *,
    max_gap: float = 0.25,
    label: str = "series",
) -> tuple[NDArray[np.float64], NDArray[np.float64], Repair]:
    """Fill NaN samples and missing frames by linear interpolation, and say so.

    Missing frames are steps longer than 1.5 times the median step: the missing clock
    ticks are inserted and treated like NaN samples. Interior holes no longer than
    ``max_gap`` are interpolated linearly; leading and trailing NaN runs are dropped.

    Parameters
    ----------
    t : array-like, shape (n,)
        Sample times [s]; finite and strictly increasing.
    eta : array-like, shape (n,)
        Heights [any unit]; NaN marks a missing value.
    max_gap : float, optional
        Longest hole that may be interpolated [s], measured between the valid samples
        around it.
    label : str, optional
        Name used in messages (e.g. the file).

    Returns
    -------
    t : ndarray, shape (m,)
        Times on the repaired clock [s].
    eta : ndarray, shape (m,)
        Heights without NaN.
    repair : Repair
        What was changed (``repair.changed`` is False for a clean series).

    Raises
    ------
    ShapeError
        Bad shapes, non-finite or non-increasing times, infinite heights, fewer than two
        valid samples, or a hole longer than ``max_gap``.

    Examples
    --------
    >>> t, eta, rep = repair_gaps([0.0, 0.1, 0.2, 0.3], [0.0, float("nan"), 2.0, 3.0])
    >>> eta.tolist(), rep.n_interpolated
    ([0.0, 1.0, 2.0, 3.0], 1)
    """
    if not max_gap > 0:
        msg = f"max_gap must be > 0 s, got {max_gap}"
        raise ConfigError(msg)
    t_arr = np.asarray(t, dtype=np.float64)
    e_arr = np.asarray(eta, dtype=np.float64)
    if t_arr.ndim != 1 or e_arr.shape != t_arr.shape or t_arr.size < 2:
        msg = (
            f"Expected {label} as t and eta of equal shape (n,) with n >= 2, "
            f"got shapes {t_arr.shape} and {e_arr.shape}"
        )
        raise ShapeError(msg)
    if np.isinf(e_arr).any():
        i = int(np.flatnonzero(np.isinf(e_arr))[0])
        msg = f"{label}: eta[{i}] is {e_arr[i]}; infinite values cannot be repaired"
        raise ShapeError(msg)
    _check_pair(t_arr, np.zeros_like(t_arr), label)  # time checks only
    # 1. re-insert missing clock ticks
    steps = np.diff(t_arr)
    dt = float(np.median(steps))
    inserted = 0
    if (steps > 1.5 * dt).any():
        new_t = [t_arr[:1]]
        new_e = [e_arr[:1]]
        for i, step in enumerate(steps):
            if step > 1.5 * dt:
                n_miss = round(step / dt) - 1
                ticks = t_arr[i] + step * np.arange(1, n_miss + 1) / (n_miss + 1)
                new_t.append(ticks)
                new_e.append(np.full(n_miss, np.nan))
                inserted += n_miss
            new_t.append(t_arr[i + 1 : i + 2])
            new_e.append(e_arr[i + 1 : i + 2])
        t_arr = np.concatenate(new_t)
        e_arr = np.concatenate(new_e)
    # 2. trim and fill NaN
    valid = np.isfinite(e_arr)
    if valid.sum() < 2:
        n_ok = int(valid.sum())
        msg = f"{label}: fewer than two valid samples ({n_ok} of {valid.size})"
        raise ShapeError(msg)
    first = int(np.argmax(valid))
    last = valid.size - 1 - int(np.argmax(valid[::-1]))
    head, tail = first, valid.size - 1 - last
    t_arr, e_arr, valid = (
        t_arr[first : last + 1],
        e_arr[first : last + 1],
        valid[first : last + 1],
    )
    filled: list[tuple[float, float, int]] = []
    if not valid.all():
        bad = ~valid
        edges = np.diff(bad.astype(np.int8))
        starts = np.flatnonzero(edges == 1) + 1
        ends = np.flatnonzero(edges == -1)  # last NaN index of each run
        for a, b in zip(starts, ends, strict=True):
            span = float(t_arr[b + 1] - t_arr[a - 1])
            if span > max_gap:
                msg = (
                    f"{label}: a hole of {b - a + 1} sample(s) from "
                    f"t = {t_arr[a]:.3f} s "
                    f"to {t_arr[b]:.3f} s spans {span:.3f} s between valid samples, "
                    f"more than max_gap = {max_gap} s; it cannot be interpolated"
                )
                raise ShapeError(msg)
            filled.append((float(t_arr[a]), float(t_arr[b]), int(b - a + 1)))
        e_arr = e_arr.copy()
        e_arr[bad] = np.interp(t_arr[bad], t_arr[valid], e_arr[valid])
    return t_arr, e_arr, Repair(tuple(filled), inserted, head, tail)


def _parse_header(
    header: list[str], path: Path, line: int = 1
) -> tuple[int | None, int | None, list[tuple[int, str | None, float]]]:
    """Time columns and the height column(s) ``(index, model name or None, scale)``."""
    names = [h.strip().lower() for h in header]
    frame_col = names.index("frame") if "frame" in names else None
    time_col = next((names.index(c) for c in _TIME_COLUMNS if c in names), None)
    if frame_col is None and time_col is None:
        msg = (
            f"{path}, line {line} (header): no time column; expected one of frame, "
            f"{', '.join(_TIME_COLUMNS)} (got {header})"
        )
        raise DataFileError(msg)
    eta_cols = [i for i, n in enumerate(names) if n.startswith("eta")]
    if not eta_cols:
        msg = (
            f"{path}, line {line} (header): no sloshing-height column; expected a header with a column named "
            f"eta_mm, eta_m or eta [m] (got {header})"
        )
        raise DataFileError(msg)
    exact = [i for i in eta_cols if names[i] in _EXACT_HEIGHT]
    if len(exact) == 1:
        return frame_col, time_col, [(exact[0], None, _EXACT_HEIGHT[names[exact[0]]])]
    if len(exact) > 1:
        cols = [header[i] for i in exact]
        msg = f"{path}, line {line} (header): several height columns {cols}; keep one"
        raise DataFileError(msg)
    # `sloshlab predict --model all`: eta_<MODEL> next to direction_rad_<MODEL> [m]
    models: list[tuple[int, str | None, float]] = [
        (i, header[i].strip()[4:], 1.0)
        for i in eta_cols
        if f"direction_rad_{names[i][4:]}" in names
    ]
    if models:
        return frame_col, time_col, models
    unit_cols = [i for i in eta_cols if names[i].rsplit("_", 1)[-1] in _UNIT_SCALE]
    if len(unit_cols) == 1:
        i = unit_cols[0]
        return (
            frame_col,
            time_col,
            [(i, None, _UNIT_SCALE[names[i].rsplit("_", 1)[-1]])],
        )
    if len(unit_cols) > 1:
        cols = [header[i] for i in unit_cols]
        msg = f"{path}, line {line} (header): several height columns {cols}; keep one"
        raise DataFileError(msg)
    msg = (
        f"{path}, line {line} (header): height column(s) {[header[i] for i in eta_cols]} do not say their "
        "unit; name the column eta_mm or eta_m (eta alone means metres)"
    )
    raise DataFileError(msg)


def _read_all(
    path: str | Path,
    *,
    fps: float | None,
    repair: bool,
    max_gap: float,
) -> list[Series]:
    path = Path(path)
    if fps is not None and not fps > 0:
        msg = f"fps must be > 0 Hz, got {fps}"
        raise ConfigError(msg)
    table = read_table(
        path, sep=",", header="required", skip_empty_rows=True, min_rows=2
    )
    header = list(table.header or ())
    lines = [table.first_line, *table.lines.tolist()]  # the header's, then the rows'
    frame_col, time_col, heights = _parse_header(header, path, lines[0])
    use_frame = frame_col is not None and (fps is not None or time_col is None)
    tcol = frame_col if use_frame else time_col
    assert tcol is not None
    t_raw = table.column(tcol, what="time", missing=True)
    if use_frame:
        t_raw = t_raw / (60.0 if fps is None else fps)  # 60: the lab cameras' nominal
    bad_t = np.flatnonzero(~np.isfinite(t_raw))
    if bad_t.size:
        msg = f"{path}, line {lines[int(bad_t[0]) + 1]}: the time is missing or not finite"
        raise DataFileError(msg)
    back = np.flatnonzero(~(np.diff(t_raw) > 0))
    if back.size:
        k = int(back[0]) + 1
        word = "repeats" if t_raw[k] == t_raw[k - 1] else "goes back to"
        msg = (
            f"{path}, line {lines[k + 1]}: the time {word} {float(t_raw[k])!r} s after "
            f"{float(t_raw[k - 1])!r} s (line {lines[k]}); time must be strictly increasing"
        )
        raise DataFileError(msg)
    if np.abs(t_raw).max() > MAX_PLAUSIBLE_TIME:
        k = int(np.argmax(np.abs(t_raw)))
        msg = (
            f"{path}, line {lines[k + 1]}: the time {float(t_raw[k])!r} s is beyond "
            f"{MAX_PLAUSIBLE_TIME:g} s; not plausible"
        )
        raise DataFileError(msg)
    out = []
    for col, model, scale in heights:
        eta = table.column(col, what="height", missing=True)
        with np.errstate(invalid="ignore"):
            too_big = np.flatnonzero(
                np.isinf(eta) | (np.abs(eta * scale) > MAX_PLAUSIBLE_ETA)
            )
        if too_big.size:
            k = int(too_big[0])
            msg = (
                f"{path}, line {lines[k + 1]}, column {header[col]!r}: |eta| = "
                f"{abs(eta[k] * scale):.4g} m is above the plausible {MAX_PLAUSIBLE_ETA} m"
                + ("" if np.isinf(eta[k]) else "; are the values in mm but labelled m?")
            )
            raise DataFileError(msg)
        missing = np.flatnonzero(np.isnan(eta))
        if (
            not repair
            and missing.size
            and not (
                model is not None and len(heights) > 1 and missing.size == eta.size
            )
        ):
            k = int(missing[0])
            msg = (
                f"{path}, line {lines[k + 1]}, column {header[col]!r}: the height is "
                f"missing or NaN ({missing.size} non-finite sample(s)); read with "
                "repair=True to interpolate short holes"
            )
            raise DataFileError(msg)
        label = f"{path}" if model is None else f"{path} column {header[col]!r}"
        if model is not None and len(heights) > 1 and np.isnan(eta).all():
            # `sloshlab predict --model all` writes a model that failed as an empty column
            warnings.warn(f"{label} is empty (the model failed); skipped", stacklevel=3)
            continue
        try:
            if repair:
                t, eta, rep = repair_gaps(t_raw, eta, max_gap=max_gap, label=label)
            else:
                t, rep = t_raw, Repair()
            series = Series(
                t,
                eta * scale,
                model or path.stem,
                str(path),
                rep if rep.changed else None,
            )
        except ShapeError as err:
            raise DataFileError(str(err)) from err
        peak = float(np.max(np.abs(series.eta)))
        if peak > MAX_PLAUSIBLE_ETA:
            msg = (
                f"{path}: |eta| reaches {peak:.4g} m in column {header[col]!r}, above "
                f"the plausible {MAX_PLAUSIBLE_ETA} m; are the values in mm but "
                "labelled m?"
            )
            raise DataFileError(msg)
        out.append(series)
    return out


def read_series_csv(
    path: str | Path,
    *,
    fps: float | None = None,
    name: str | None = None,
    repair: bool = True,
    max_gap: float = 0.25,
) -> Series:
    """Read one sloshing-height series from a CSV with a header.

    Recognised columns: time ``frame`` (with ``fps``), ``t_frame_over_60_s``, ``t_s``,
    ``time_s``, ``t``; height ``eta_mm`` [mm], ``eta_m`` or ``eta_sim_m`` [m], or
    ``eta`` [m] (SI when the name carries no unit, as ``sloshlab predict`` writes it).
    The lab's measured files (``frame,t_stored_s,t_frame_over_60_s,eta_mm``), the CSVs
    of ``sloshlab predict`` and of :func:`write_series_csv` all work. Empty cells and
    ``nan`` are missing values.

    Parameters
    ----------
    path : str or Path
        The CSV file (``,`` separated, one header line).
    fps : float or None, optional
        Camera frame rate [Hz]. When given and the file has a ``frame`` column, times
        are ``frame / fps`` (e.g. 59.94 for a GoPro whose clock is not exactly 60).
    name : str or None, optional
        Series name; default the file stem.
    repair : bool, optional
        If True (default) NaN values and missing frames are interpolated (see
        :func:`repair_gaps`) and recorded in ``Series.repair``; if False they raise.
    max_gap : float, optional
        Longest hole that may be interpolated [s].

    Returns
    -------
    Series
        Times [s] and heights [m].

    Raises
    ------
    DataFileError
        Missing file, missing or ambiguous columns (a file with several models: use
        :func:`read_predictions`), a cell that is not a number (with its line), a hole
        that cannot be repaired, a non-increasing time, or heights too large to be
        metres (a mm column labelled m).
    """
    series = _read_all(path, fps=fps, repair=repair, max_gap=max_gap)
    if len(series) > 1:
        msg = (
            f"{path}: holds {len(series)} models ({', '.join(s.name for s in series)}); "
            "read it with read_predictions"
        )
        raise DataFileError(msg)
    (one,) = series
    return one if name is None else Series(one.t, one.eta, name, one.source, one.repair)


def read_predictions(
    path: str | Path, *, repair: bool = True, max_gap: float = 0.25
) -> list[Series]:
    """Read every model series of a prediction CSV.

    A file with one height column gives one series named after the file stem; the
    output of ``sloshlab predict --model all`` (``eta_<MODEL>`` next to
    ``direction_rad_<MODEL>``, in m) gives one series per model, named ``<MODEL>``.
    Other rules as :func:`read_series_csv`.

    Returns
    -------
    list of Series
    """
    return _read_all(path, fps=None, repair=repair, max_gap=max_gap)


def write_series_csv(path: str | Path, series: Series) -> Path:
    """Write ``t_s,eta_m`` (SI) so that :func:`read_series_csv` reads it back.

    Returns
    -------
    Path
        The file written.
    """
    return write_table(path, {"t_s": series.t, "eta_m": series.eta})


def check_unit_consistency(
    measured: Series, model: Series, *, strict: bool = True
) -> None:
    """Refuse a pair of series whose peaks differ by a unit-like factor.

    Raises
    ------
    ConfigError
        If ``max|eta|`` of one series is more than ``UNIT_RATIO_LIMIT`` times that of
        the other (a mm/m mix-up gives 1000), when ``strict`` is True; otherwise a
        ``UserWarning``.
    """
    pm = float(np.max(np.abs(measured.eta)))
    pp = float(np.max(np.abs(model.eta)))
    lo, hi = min(pm, pp), max(pm, pp)
    if lo == 0.0:
        return  # a flat series says nothing about units
    if hi / lo > UNIT_RATIO_LIMIT:
        ratio = hi / lo
        msg = (
            f"units look inconsistent: {model.name or 'model'} peaks at {pp:.4g} m and "
            f"{measured.name or 'measured'} at {pm:.4g} m (ratio {ratio:.3g} > "
            f"{UNIT_RATIO_LIMIT:g}); is one of them in mm and the other in m?"
        )
        if strict:
            raise ConfigError(msg)
        import warnings

        warnings.warn(msg, UserWarning, stacklevel=2)
