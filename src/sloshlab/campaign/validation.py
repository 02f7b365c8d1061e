"""Validate sloshing models against a measured data set (orchestration).

For every measured series in a data set that has a matching end-effector motion, predict
every model (:mod:`sloshlab.sloshing`, imported lazily), align and score each prediction
(:func:`~sloshlab.analysis.compare`), and collect the results for
:func:`~sloshlab.analysis.report.write_report`.

Data-set layout (the lab's MATRIX extract, ``shared/data/matrix``): measured files
``measured/<campaign>/<name>_eta.csv`` and motions ``motions/<campaign>/ee/<name>.csv``
(``;``-separated ``t,x,y,z,qx,qy,qz,qw``, pose relative to the start pose). Any folder
that holds ``*_eta.csv`` files and ``ee/`` folders somewhere below it works.

It lives in the campaign layer, not in :mod:`sloshlab.analysis`: it runs the models on a
robot's motions (orchestration), while the analysis package only aligns and scores
series it is given.
"""

from __future__ import annotations

import fnmatch
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sloshlab._progress import progress_bar
from sloshlab.analysis.compare import (
    Comparison,
    ModelComparison,
    compare,
    motion_family,
)
from sloshlab.analysis.series import Series, read_series_csv
from sloshlab.errors import ConfigError, DataFileError, SloshlabError
from sloshlab.robots.comau import get_robot as _get_robot
from sloshlab.tables import read_table

__all__ = [
    "LAB_DELTA_FRAMES",
    "LAB_Q0_2024",
    "MotionPair",
    "PreparedPair",
    "prepare_pairs",
    "score_prepared",
    "ValidationResult",
    "find_pairs",
    "motion_span_from_ee_csv",
    "validate",
]

#: Start joints of the 2024 campaign [rad] (antisloshing.md §2.3; the robot data's
#: ``matrix2024``).
#: (Read from the robot data, as ``sloshing.motion`` does, without importing
#: ``sloshlab.sloshing``: this module loads it lazily.)
_LAB = _get_robot("smartsix")
LAB_Q0_2024 = tuple(float(v) for v in _LAB.start_configurations["matrix2024"])
#: The lab's tool offset along the flange z axis [m] (the robot data's ``tool_offset``).
LAB_TOOL_OFFSET = float(_LAB.tool_offset[2])
#: The lab's manual frame offsets Δ for the peak alignment, per motion
#: (``sensAnalysisFObj.m`` via antisloshing.md §1.6 and sloshing_models.md §8.1; paper
#: codes Se2, Se3, Sg2, Sg3, Tc3, Tg3; every other motion has Δ = 0).
LAB_DELTA_FRAMES = {
    "LE_2D_0m_5s_900deg": 30,
    "LE_3D_0m_5s_900deg": -2,
    "TRD_2D_0.3m_2.2s_270deg": -5,
    "TRD_3D_0.3m_2.8s_270deg": -1,
    "Tilt_RD_3D_0.3m_6.5s_30deg": 40,
    "Tilt_TRD_3D_0.3m_2.5s_30deg": -5,
}


@dataclass(frozen=True, slots=True)
class MotionPair:
    """A measured series and the motion that produced it."""

    name: str
    measured: Path
    ee: Path


@dataclass(frozen=True, slots=True)
class ValidationResult:
    """Everything ``validate`` produced.

    Attributes
    ----------
    comparisons : tuple of Comparison
        One per motion that had at least one successful model.
    failures : tuple of (str, str, str)
        ``(motion, model, reason)`` for every pair that could not be predicted or
        scored (``model`` is ``"*"`` when the whole motion failed).
    models : tuple of str
        Models that were run.
    timings : dict
        Seconds spent reading motions (``motion_s``), predicting (``predict_s``, the
        first call includes the models' JIT compilation) and comparing.
    """

    comparisons: tuple[Comparison, ...]
    failures: tuple[tuple[str, str, str], ...]
    models: tuple[str, ...]
    timings: dict[str, float] = field(default_factory=dict)


def find_pairs(
    dataset: str | Path, *, patterns: Sequence[str] = ()
) -> list[MotionPair]:
    """Measured ``*_eta.csv`` files paired with ``ee/<name>.csv`` motions by basename.

    Parameters
    ----------
    dataset : str or Path
        Data-set folder.
    patterns : sequence of str, optional
        Shell patterns on the motion name (``"TRD_*"``); default all.

    Returns
    -------
    list of MotionPair
        Sorted by name. Measured files without a motion are left out (see
        :func:`validate`, which reports them).

    Raises
    ------
    DataFileError
        If the folder does not exist or holds no measured series.
    """
    root = Path(dataset)
    if not root.is_dir():
        msg = f"data set folder {root} does not exist"
        raise DataFileError(msg)
    measured = sorted(root.rglob("*_eta.csv"))
    if not measured:
        msg = f"{root}: no measured series (*_eta.csv) found below it"
        raise DataFileError(msg)
    ee = {p.stem: p for p in sorted(root.rglob("*.csv")) if p.parent.name == "ee"}
    pairs = []
    for m in measured:
        name = m.stem.removesuffix("_eta")
        if patterns and not any(fnmatch.fnmatchcase(name, pat) for pat in patterns):
            continue
        if name in ee:
            pairs.append(MotionPair(name, m, ee[name]))
    return pairs


def _matching_pairs(dataset: str | Path, patterns: Sequence[str]) -> list[MotionPair]:
    """Return :func:`find_pairs`, refusing an empty result (DataFileError, named)."""
    pairs = find_pairs(dataset, patterns=patterns)
    if not pairs:
        msg = f"{dataset}: no measured series with a matching ee/<name>.csv motion"
        if patterns:
            msg += f" for patterns {list(patterns)}"
        raise DataFileError(msg)
    return pairs


def motion_span_from_ee_csv(path: str | Path) -> tuple[float, float]:
    """Start and end of the motion in an EE CSV [s]: the rest rows around it.

    The start is the last sample equal to the first pose, the end the first sample
    equal to the last pose (to 1e-12 m and in the quaternion).

    Raises
    ------
    DataFileError
        Unreadable file, fewer than 8 columns, or no motion at all.
    """
    path = Path(path)
    data = read_table(path, sep=";", header="none", min_rows=2).numbers()
    if data.shape[1] < 8:
        msg = f"{path}: expected ';'-separated t,x,y,z,qx,qy,qz,qw, got {data.shape}"
        raise DataFileError(msg)
    pose = data[:, 1:8]
    moved = np.abs(pose - pose[0]).max(axis=1) > 1e-12
    if not moved.any():
        msg = f"{path}: the pose never changes; there is no motion to compare"
        raise DataFileError(msg)
    first = int(np.argmax(moved))
    settled = np.abs(pose - pose[-1]).max(axis=1) > 1e-12
    last = data.shape[0] - 1 - int(np.argmax(settled[::-1]))
    return float(data[max(first - 1, 0), 0]), float(
        data[min(last + 1, data.shape[0] - 1), 0]
    )


def validate(
    dataset: str | Path,
    *,
    models: Sequence[str] | None = None,
    patterns: Sequence[str] = (),
    radius: float = 0.049,
    fill_height: float = 0.08,
    robot: str = "smartsix",
    q0: Sequence[float] = LAB_Q0_2024,
    tool_offset: float = LAB_TOOL_OFFSET,
    method: str = "xcorr",
    align_on: str | None = None,
    fps: float | None = None,
    residual_factor: float = 1.0,
    window_factor: float = 1.5,
    progress: bool = True,
    on_pair: Callable[[str, str], None] | None = None,
    container: Any = None,
    predict_options: Mapping[str, Any] | None = None,
) -> ValidationResult:
    """Predict every model for every measured motion, align and score.

    Parameters
    ----------
    dataset : str or Path
        Data-set folder (see the module docstring).
    models : sequence of str or None, optional
        Model names; default every name in ``sloshlab.sloshing.MODEL_NAMES``.
    patterns : sequence of str, optional
        Shell patterns selecting motions by name.
    radius, fill_height : float, optional
        Container radius and static fill height [m] (lab: 0.049, 0.08).
    robot : str
        Robot that ran the motions (:func:`sloshlab.robots.get_robot` name); its
        kinematics turn the EE files into container motions.
    q0 : sequence of float, optional
        Start joints of the motions [rad] (default: the lab's 2024 start, Smart SiX).
    tool_offset : float, optional
        TCP offset along the flange z [m] (default: the lab's Smart SiX tool).
    method, align_on : optional
        Alignment (see :func:`~sloshlab.analysis.compare`). With ``method="peak"`` the
        lab's manual offsets :data:`LAB_DELTA_FRAMES` are applied, and
        ``align_on="L1"`` reproduces the lab's choice of reference model.
    fps : float or None, optional
        Camera frame rate [Hz] (default: the files' 60 fps clock).
    residual_factor : float, optional
        The model is simulated up to ``motion end + residual_factor * Te`` (lab: 2 Te
        from the motion start).
    window_factor : float, optional
        Scored window length from the motion start, in units of Te (lab: 1.5).
    progress : bool, optional
        Show a tqdm progress bar (the ``progress`` extra).
    on_pair : callable or None, optional
        Called with ``(motion, model)`` after each pair (for callers' own progress).
    container : sloshlab.sloshing.Container or None, optional
        Container and liquid parameters (e.g. identified ones); default
        ``Container(radius, fill_height)`` with the theory omega and zeta.
    predict_options : mapping or None, optional
        Keyword options passed to every ``sloshlab.sloshing.predict`` call.

    Returns
    -------
    ValidationResult

    Raises
    ------
    DataFileError
        No data set or no pairs.
    ConfigError
        Unknown model names or bad factors.
    """
    import sloshlab.sloshing as sloshing

    if not (residual_factor >= 0 and window_factor > 0):
        msg = (
            "residual_factor must be >= 0 and window_factor > 0, got "
            f"{residual_factor}, {window_factor}"
        )
        raise ConfigError(msg)
    names = tuple(models) if models else tuple(sloshing.MODEL_NAMES)
    unknown = [m for m in names if m not in sloshing.MODEL_NAMES]
    if unknown:
        msg = f"unknown model(s) {unknown}; known: {', '.join(sloshing.MODEL_NAMES)}"
        raise ConfigError(msg)
    pairs = _matching_pairs(dataset, patterns)
    if container is None:
        container = sloshing.Container(radius=radius, fill_height=fill_height)
    popts = dict(predict_options or {})
    bar = progress_bar(
        len(pairs) * len(names), "validate", unit="model", enabled=progress
    )
    comparisons: list[Comparison] = []
    failures: list[tuple[str, str, str]] = []
    timings = {"motion_s": 0.0, "predict_s": 0.0, "compare_s": 0.0}
    try:
        for pair in pairs:
            bar.set_postfix_str(pair.name)
            t0 = time.perf_counter()
            try:
                measured = read_series_csv(pair.measured, fps=fps, name="measured")
                start, end = motion_span_from_ee_csv(pair.ee)
                motion = sloshing.motion_from_ee_csv(
                    pair.ee, robot=robot, q0=q0, tool_offset=tool_offset
                )
                te = end - start
                motion = motion.extended(
                    end + residual_factor * te - float(motion.t[0])
                )
                timings["motion_s"] += time.perf_counter() - t0
            except SloshlabError as err:
                failures.append((pair.name, "*", str(err)))
                bar.update(len(names))
                continue
            series: list[Series] = []
            for model in names:
                t0 = time.perf_counter()
                try:
                    res = sloshing.predict(motion, container, model, **popts)
                except SloshlabError as err:
                    failures.append((pair.name, model, str(err)))
                else:
                    eta = np.asarray(res.eta, dtype=np.float64)
                    if np.isfinite(eta).all():
                        series.append(Series(res.t, eta, model, f"{pair.ee}"))
                    else:
                        i = int(np.flatnonzero(~np.isfinite(eta))[0])
                        failures.append(
                            (
                                pair.name,
                                model,
                                f"prediction is not finite at t = {res.t[i]:.3f} s",
                            )
                        )
                timings["predict_s"] += time.perf_counter() - t0
                bar.update(1)
                if on_pair is not None:
                    on_pair(pair.name, model)
            if not series:
                continue
            t0 = time.perf_counter()
            window = (start, min(start + window_factor * te, float(series[0].t[-1])))
            opts: dict[str, Any] = {
                "window": window,
                "motion": (start, end),
                "name": pair.name,
            }
            delta = LAB_DELTA_FRAMES.get(pair.name, 0) if method == "peak" else 0
            ref_shift = None
            if align_on is not None:
                ref = [s for s in series if s.name == align_on]
                problem = "its prediction failed" if not ref else None
                if ref:
                    try:
                        ref_cmp = compare(
                            measured, ref, method=method, delta_frames=delta, **opts
                        )
                        ref_shift = ref_cmp.results[0].alignment.shift
                    except SloshlabError as err:
                        problem = str(err)
                if problem is not None:
                    failures.append(
                        (
                            pair.name,
                            align_on,
                            f"alignment reference failed ({problem}); each model aligned "
                            "on its own",
                        )
                    )
            results: list[ModelComparison] = []
            meas_used = measured
            # one model at a time, so that one bad model cannot sink the rest
            for s in series:
                try:
                    if ref_shift is None:
                        c = compare(
                            measured, [s], method=method, delta_frames=delta, **opts
                        )
                    else:
                        c = compare(
                            measured, [s], method="manual", shift=ref_shift, **opts
                        )
                except SloshlabError as err:
                    failures.append((pair.name, s.name, str(err)))
                    continue
                meas_used = c.measured
                results.extend(c.results)
            if results:
                label = method if ref_shift is None else f"{method} on {align_on}"
                comparisons.append(
                    Comparison(
                        meas_used,
                        tuple(results),
                        pair.name,
                        motion_family(pair.name),
                        label,
                        (start, end),
                    )
                )
            timings["compare_s"] += time.perf_counter() - t0
    finally:
        bar.close()
    return ValidationResult(tuple(comparisons), tuple(failures), names, timings)


@dataclass(frozen=True, slots=True)
class PreparedPair:
    """A measured series with its model input, ready to be predicted and scored.

    Attributes
    ----------
    name, family : str
        Motion name and trajectory family (:func:`motion_family`).
    measured : Series
        The measurement [s, m].
    motion : sloshlab.sloshing.ContainerMotion
        Model input, extended to ``end + residual_factor * Te``.
    span : (float, float)
        Motion start and end on the motion clock [s].
    window : (float, float)
        Scored window [s] (1.5 Te from the start by default).
    """

    name: str
    family: str
    measured: Series
    motion: Any
    span: tuple[float, float]
    window: tuple[float, float]


def prepare_pairs(
    dataset: str | Path,
    *,
    patterns: Sequence[str] = (),
    robot: str = "smartsix",
    q0: Sequence[float] = LAB_Q0_2024,
    tool_offset: float = LAB_TOOL_OFFSET,
    fps: float | None = None,
    residual_factor: float = 1.0,
    window_factor: float = 1.5,
) -> list[PreparedPair]:
    """Read every pair of a data set once (as :func:`validate` does) for many scorings.

    Used by ``sloshlab identify``, which predicts the same motions with many parameter
    sets. Arguments as :func:`validate`.

    Raises
    ------
    DataFileError
        No pairs, or a pair whose files cannot be read (named).
    """
    import sloshlab.sloshing as sloshing

    pairs = _matching_pairs(dataset, patterns)
    out = []
    for pair in pairs:
        measured = read_series_csv(pair.measured, fps=fps, name="measured")
        start, end = motion_span_from_ee_csv(pair.ee)
        motion = sloshing.motion_from_ee_csv(
            pair.ee, robot=robot, q0=q0, tool_offset=tool_offset
        )
        te = end - start
        motion = motion.extended(end + residual_factor * te - float(motion.t[0]))
        t_end = float(motion.t[-1])
        window = (start, min(start + window_factor * te, t_end))
        out.append(
            PreparedPair(
                pair.name,
                motion_family(pair.name),
                measured,
                motion,
                (start, end),
                window,
            )
        )
    return out


def score_prepared(
    pair: PreparedPair,
    container: Any,
    model: str,
    *,
    method: str = "xcorr",
    predict_options: Mapping[str, Any] | None = None,
) -> ModelComparison:
    """Predict one model on a prepared pair, align it and score it.

    Raises
    ------
    SloshlabError
        The prediction failed or is not finite (the time is named), or the alignment
        failed.
    """
    import sloshlab.sloshing as sloshing

    res = sloshing.predict(pair.motion, container, model, **dict(predict_options or {}))
    eta = np.asarray(res.eta, dtype=np.float64)
    if not np.isfinite(eta).all():
        i = int(np.flatnonzero(~np.isfinite(eta))[0])
        msg = f"{pair.name} / {model}: prediction is not finite at t = {res.t[i]:.3f} s"
        raise SloshlabError(msg)
    delta = LAB_DELTA_FRAMES.get(pair.name, 0) if method == "peak" else 0
    c = compare(
        pair.measured,
        [Series(res.t, eta, model, pair.name)],
        method=method,
        delta_frames=delta,
        window=pair.window,
        motion=pair.span,
        name=pair.name,
    )
    return c.results[0]
