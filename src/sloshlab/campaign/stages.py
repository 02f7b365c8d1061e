"""The stages of one campaign motion: plan, execute, predict, film, compare.

Each stage is a function of plain inputs (a :class:`WorkItem` and earlier stage
results) whose result is stored by :class:`~sloshlab.campaign.store.Store` under the
hash of those inputs, so a rerun recomputes nothing valid on disk and a Dask worker
computes exactly what the serial run computes.

* **plan** -- the test motion's end-effector trajectory (the lab's relative EE CSV, or a
  trajectory family), solved continuously on the arm from the motion's start
  configuration (:func:`sloshlab.robots.solve_relative_tcp_path`) and checked with the
  test-motion velocity rule (warning above v_max/2, failure above v_max/safety_factor);
* **execute** -- a generated joint move to the start configuration (stretched to
  v_max/2, :func:`sloshlab.trajectory.plan_joint_move`), the test motion, a rest of
  ``settle_s``, and the return move, all streamed by
  :class:`~sloshlab.execution.streamer.Streamer` to the backend's driver interface
  (MuJoCo on simulated time for ``sim``, the driver topics on the wall clock for
  ``ros1``/``dds``); records the commanded and the achieved joints and writes the
  MCAP log of the test motion;
* **predict** -- every model from the container motion the arm achieved (forward
  kinematics of the achieved joints with the campaign's tool);
* **film** (``sim``, where asked) -- both support cameras rendered over a virtual liquid
  following the multi-mode reference, then measured from the two videos alone;
* **compare** -- every model against the measurement (the measured file, the lab's
  videos, or the filmed virtual liquid) with :func:`sloshlab.analysis.compare`.

The plan stage and :class:`WorkItem` live in :mod:`.plan`, the execute stage in
:mod:`.execute`, the predict, film and compare stages here; every name stays
importable from this module.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.campaign.execute import (
    _Executor,
    _SimExecutor,
    _stream,
    _TopicExecutor,
    active_streamer,
    execute_item,
    executed_key,
)
from sloshlab.campaign.plan import (
    MOVE_SAFETY_FACTOR,
    PRE_REST,
    STREAM_DT,
    WorkItem,
    _ee_motion_unshaped,
    _tool,
    check_test_motion,
    ee_motion,
    motion_span,
    plan_item,
)
from sloshlab.campaign.store import Store, file_digest, stage_key
from sloshlab.errors import SloshlabError

__all__ = [
    "MOVE_SAFETY_FACTOR",
    "PRE_REST",
    "STREAM_DT",
    "WorkItem",
    "active_streamer",
    "analyse_item",
    "check_test_motion",
    "ee_motion",
    "execute_item",
    "executed_key",
    "motion_span",
    "plan_item",
]

#: Private names of the plan and execute stages kept importable from here.
_MOVED = (_Executor, _SimExecutor, _TopicExecutor, _stream, _ee_motion_unshaped)

#: Recent model inputs (ContainerMotion) by (execution key, end time) -- per process.
_MOTIONS: dict[tuple[str, float], Any] = {}


def _achieved_motion(item: WorkItem, exe: dict[str, Any], store: Store) -> Any:
    from sloshlab.robots import fk, get_robot
    from sloshlab.sloshing import motion_from_ee

    got = store.load("execute", exe["key"], count=False)
    assert got is not None
    arr = got[1]
    robot = get_robot(item.robot)
    poses = fk(robot, arr["q"], tool=_tool(item))
    return motion_from_ee(arr["t"], poses)


def _predict(
    item: WorkItem,
    exe: dict[str, Any],
    plan: dict[str, Any],
    model: str,
    store: Store,
    cache: dict[str, Any],
) -> dict[str, Any]:
    import sloshlab.sloshing as sloshing

    start, end = plan["span"]
    te = end - start
    key = stage_key(
        "predict",
        {
            "execute": exe["key"],
            "model": model,
            "container": (item.radius, item.fill_height),
            "tail": item.residual_factor,
        },
    )
    hit = store.load("predict", key)
    if hit is not None:
        return {**hit[0], "key": key}
    if "motion" not in cache:
        # the model input depends on the execution and the tail only: a sweep over the
        # container or the models reuses it (within a process; it is cheap to rebuild)
        mkey = (exe["key"], end + item.residual_factor * te)
        if mkey not in _MOTIONS:
            m = _achieved_motion(item, exe, store)
            if len(_MOTIONS) >= 8:
                _MOTIONS.pop(next(iter(_MOTIONS)))
            _MOTIONS[mkey] = m.extended(mkey[1] - float(m.t[0]))
        cache["motion"] = _MOTIONS[mkey]
    container = sloshing.Container(radius=item.radius, fill_height=item.fill_height)
    meta: dict[str, Any] = {"model": model}
    arrays: dict[str, NDArray[Any]] = {}
    try:
        import warnings

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = sloshing.predict(cache["motion"], container, model)
        meta["warnings"] = sorted({str(w.message) for w in caught})
    except SloshlabError as err:
        meta.update(status="predict-failed", reason=str(err))
    else:
        eta = np.asarray(res.eta, dtype=np.float64)
        if np.isfinite(eta).all():
            meta.update(status="ok", peak_m=float(np.abs(eta).max()))
            arrays = {"t": np.asarray(res.t, dtype=np.float64), "eta": eta}
        else:
            i = int(np.flatnonzero(~np.isfinite(eta))[0])
            meta.update(
                status="predict-failed",
                reason=f"prediction is not finite at t = {res.t[i]:.3f} s",
            )
    store.save("predict", key, meta, arrays)
    return {**meta, "key": key}


_FILM_LEAD_IN_S = 1.0
"""Rest filmed before the motion [s]: covers the right camera's 0.24 s start delay and
the measurement's 20 rest frames (0.33 s at 60 fps) with margin."""


def _film(item: WorkItem, exe: dict[str, Any], store: Store) -> dict[str, Any]:
    """Render both cameras over the virtual liquid and measure the videos (cached)."""
    key = stage_key(
        "film",
        {
            "execute": exe["key"],
            "container": (item.radius, item.fill_height),
            "rest_lead_in_s": _FILM_LEAD_IN_S,
        },
    )
    hit = store.load("film", key)
    if hit is not None:
        return {**hit[0], "key": key}
    from fractions import Fraction

    from sloshlab.campaign.virtual_liquid import PredictedSurface, container_azimuth
    from sloshlab.robots import fk, get_robot
    from sloshlab.sloshing import Container, motion_from_ee, predict
    from sloshlab.vision import measure_experiment
    from sloshlab.vision.synthetic import default_rig, write_synthetic_experiment

    got = store.load("execute", exe["key"], count=False)
    assert got is not None
    arr = got[1]
    robot = get_robot(item.robot)
    poses = fk(robot, arr["q"], tool=_tool(item))
    t = arr["t"]
    container = Container(radius=item.radius, fill_height=item.fill_height)
    motion = motion_from_ee(t, poses)
    truth = predict(motion, container, "multimode")
    # the cameras ride on the support: the surface is rendered in the container frame,
    # tilted or not (the prediction's direction is in its twist-free frame)
    azimuth = container_azimuth(truth.direction, motion, poses)
    rig = default_rig(640, 360)
    # The executed motion starts at t = 0, but the measurement takes its rest plane from
    # the first frames: film the liquid at rest for _FILM_LEAD_IN_S first (the camera
    # clock is t + lead), or the rest plane is a tilted surface and every sample reads
    # |slope - that tilt| (issue 15, +10-22 % at the peak).
    lead = _FILM_LEAD_IN_S
    surface = PredictedSurface.from_prediction(t + lead, truth.eta, azimuth, rig.radius)
    video_dir = Path(item.out) / "videos" / item.label
    meta: dict[str, Any] = {}
    try:
        exp = write_synthetic_experiment(
            video_dir,
            rig=rig,
            duration=float(t[-1]) + lead,
            fps=Fraction(60000, 1001),
            motion=surface,
            noise=2.0,
            seed=1,
        )
        meas = measure_experiment(video_dir)
        ok = np.isfinite(meas.eta)
        err = meas.eta[ok] - exp.eta(meas.t[ok])
        meta.update(
            status="ok",
            sync_error_s=abs(float(meas.sync_offset) - exp.offset),
            measurement_rms_m=float(np.sqrt(np.mean(err**2))),
            videos=str(video_dir.relative_to(item.out)),
        )
        t_f, eta_f = meas.filled()  # outlier frames interpolated: a regular clock
        keep = t_f >= lead  # back on the motion's clock, rest lead-in dropped
        arrays = {"t": t_f[keep] - lead, "eta": eta_f[keep]}
    except SloshlabError as err_:
        meta.update(status="film-failed", reason=str(err_))
        arrays = {}
    store.save("film", key, meta, arrays)
    return {**meta, "key": key}


def _measure_videos(item: WorkItem, store: Store) -> dict[str, Any]:
    """Measure the lab's two videos of a real run (cached on the videos' bytes)."""
    from sloshlab.errors import ConfigError

    folder = Path(next(iter(item.videos.values()))).parent
    key = stage_key(
        "measure", {side: file_digest(v) for side, v in item.videos.items()}
    )
    hit = store.load("measure", key)
    if hit is not None:
        return {**hit[0], "key": key}
    if not (folder / "setup.yaml").is_file():
        msg = (
            f"motions {item.motion}: videos: {folder} has no setup.yaml (the cameras' "
            "calibration and the video names, see `sloshlab measure --help`)"
        )
        raise ConfigError(msg)
    from sloshlab.vision import measure_experiment

    m = measure_experiment(folder)
    t_f, eta_f = m.filled()  # outlier frames interpolated: a regular clock
    meta = {"status": "ok", "folder": str(folder)}
    store.save("measure", key, meta, {"t": t_f, "eta": eta_f})
    return {**meta, "key": key}


def _measurement(
    item: WorkItem, exe: dict[str, Any], store: Store, info: dict[str, Any]
) -> tuple[Any, Any]:
    """Return what to compare with: ``(identity, loader)`` or ``(None, None)``.

    The identity keys the compare stage; the loader reads the series only when a
    comparison has to be computed (a resumed run reads nothing).
    """

    def from_stage(stage: str, key: str, source: str) -> Any:
        def load() -> Any:
            from sloshlab.analysis import Series

            got = store.load(stage, key, count=False)
            assert got is not None
            return Series(got[1]["t"], got[1]["eta"], name="measured", source=source)

        return load

    if item.measured:
        path = item.measured

        def load_file() -> Any:
            from sloshlab.analysis.series import read_series_csv

            return read_series_csv(path, name="measured")

        return {"source": "file", "digest": file_digest(path)}, load_file
    if item.videos:
        mv = _measure_videos(item, store)
        return {"source": "videos", "key": mv["key"]}, from_stage(
            "measure", mv["key"], mv["folder"]
        )
    if item.film:
        f = _film(item, exe, store)
        info["film"] = {k: v for k, v in f.items() if k != "key"}
        if f["status"] != "ok":
            msg = f"film: {f.get('reason', f['status'])}"
            raise SloshlabError(msg)
        return {"source": "film", "key": f["key"]}, from_stage(
            "film", f["key"], f["videos"]
        )
    return None, None


def analyse_item(
    item: WorkItem,
    plan: dict[str, Any],
    exe: dict[str, Any],
    store: Store | None = None,
) -> dict[str, Any]:
    """Predict every model, measure where there is something to measure, compare.

    Returns
    -------
    dict
        ``rows`` (one per model: peak_pred_mm, peak_measured_mm, E_pct, E_mm, status,
        ...), ``film`` and ``computed`` counters of this call.
    """
    store = store or Store(item.out)
    before = dict(store.computed)
    out: dict[str, Any] = {"rows": [], "film": None}
    if exe.get("status") != "ok":
        status = (
            plan["status"] if plan["status"] != "ok" else exe.get("status", "skipped")
        )
        reason = "; ".join(plan.get("failures", [])[:1]) or exe.get("reason", "")
        out["rows"] = [_row(item, m, status=status, detail=reason) for m in item.models]
        return out
    cache: dict[str, Any] = {}
    preds = {m: _predict(item, exe, plan, m, store, cache) for m in item.models}
    info: dict[str, Any] = {}
    try:
        ident, loader = _measurement(item, exe, store, info)
        meas_err = ""
    except SloshlabError as err:
        ident, loader, meas_err = None, None, str(err)
    out["film"] = info.get("film")
    start, end = plan["span"]
    te = end - start
    measured = None
    for model, p in preds.items():
        if p["status"] != "ok":
            out["rows"].append(
                _row(item, model, status="predict-failed", detail=p["reason"])
            )
            continue
        row = _row(
            item,
            model,
            status="ok",
            peak_pred_mm=1e3 * p["peak_m"],
            detail="; ".join(p.get("warnings", [])),
        )
        if meas_err:
            row.update(status="measure-failed", detail=meas_err)
        elif ident is not None:
            key = stage_key(
                "compare",
                {
                    "predict": p["key"],
                    "measured": ident,
                    "window": item.window_factor,
                    "span": (start, end),
                },
            )
            hit = store.load("compare", key)
            if hit is None:
                from sloshlab.analysis import Series
                from sloshlab.analysis.compare import compare

                got = store.load("predict", p["key"], count=False)
                assert got is not None
                series = Series(got[1]["t"], got[1]["eta"], name=model)
                cmeta: dict[str, Any]
                try:
                    if measured is None:
                        measured = loader()
                    window = (
                        start,
                        min(start + item.window_factor * te, float(series.t[-1])),
                    )
                    c = compare(
                        measured,
                        [series],
                        window=window,
                        motion=(start, end),
                        name=item.motion,
                    )
                    sc = c.results[0].scores
                    cmeta = {
                        "status": "ok",
                        "E_pct": float(sc.peak_error_pct),
                        "E_mm": float(sc.mae * 1e3),
                        "rmse_mm": float(sc.rmse * 1e3),
                        "peak_measured_mm": float(sc.peak_measured * 1e3),
                        "shift_s": float(c.results[0].alignment.shift),
                    }
                except SloshlabError as err:
                    cmeta = {"status": "compare-failed", "reason": str(err)}
                store.save("compare", key, cmeta)
            else:
                cmeta = hit[0]
            if cmeta["status"] == "ok":
                row.update(
                    {
                        k: cmeta[k]
                        for k in (
                            "E_pct",
                            "E_mm",
                            "rmse_mm",
                            "peak_measured_mm",
                            "shift_s",
                        )
                    }
                )
            else:
                row.update(status="compare-failed", detail=cmeta["reason"])
        out["rows"].append(row)
    out["computed"] = {
        k: v - before.get(k, 0)
        for k, v in store.computed.items()
        if v - before.get(k, 0)
    }
    return out


def _row(
    item: WorkItem,
    model: str,
    *,
    status: str,
    detail: str = "",
    peak_pred_mm: float = math.nan,
) -> dict[str, Any]:
    return {
        "point": item.point,
        "motion": item.motion,
        "model": model,
        "peak_pred_mm": peak_pred_mm,
        "peak_measured_mm": math.nan,
        "E_pct": math.nan,
        "E_mm": math.nan,
        "rmse_mm": math.nan,
        "shift_s": math.nan,
        "status": status,
        "detail": detail,
        **item.swept,
    }
