"""Run a campaign: every motion of every sweep point through every stage.

:func:`run_campaign` plans, executes, predicts, measures and compares each motion
(:mod:`sloshlab.campaign.stages`), serially or on a Dask cluster, and writes:

* ``DIR/results.csv`` -- one row per motion and model (``motion, model,
  peak_pred_mm, peak_measured_mm, E_pct, E_mm, status`` plus one column per swept key);
* ``DIR/motions.csv`` -- one row per motion: checks, execution, tracking;
* ``DIR/report.html`` -- per motion: checks, joint plot, achieved vs commanded, model vs
  measurement, ranking; per-model and per-family tables;
* ``DIR/campaign.resolved.json`` -- the campaign as run, with the versions;
* ``DIR/logs/<motion>.mcap`` -- the MCAP log of each executed test motion;
* ``DIR/stages/`` -- every stage result, keyed by the hash of its inputs (resume);
* ``DIR/run.json`` -- what this run computed and reused.

Only stages that need no robot run on Dask workers; on ``ros1``/``dds`` the robot
stage runs in this process, one motion at a time, and a motion already executed is
never executed again unless named in ``rerun``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sloshlab._progress import progress_bar
from sloshlab.campaign.spec import Campaign, SweepPoint, load_campaign
from sloshlab.campaign.stages import (
    WorkItem,
    analyse_item,
    execute_item,
    executed_key,
    plan_item,
)
from sloshlab.campaign.store import Store, atomic_write_text
from sloshlab.errors import ConfigError

__all__ = [
    "RESULT_COLUMNS",
    "CampaignResult",
    "dask_client",
    "items_of",
    "run_campaign",
]

#: The leading columns of ``results.csv``.
RESULT_COLUMNS = (
    "motion",
    "model",
    "peak_pred_mm",
    "peak_measured_mm",
    "E_pct",
    "E_mm",
    "status",
)
_EXTRA_COLUMNS = ("point", "rmse_mm", "shift_s", "detail")


@dataclass(slots=True)
class CampaignResult:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    out_dir : Path
    rows : list of dict
        The rows of ``results.csv``.
    motions : list of dict
        Per motion and point: plan, execution and film records.
    problems : list of str
        Every motion or model that was skipped or failed, with the reason.
    computed, reused : dict of str to int
        Stage results computed and reused by this run.
    wall_s : float
        Wall time [s].
    """

    out_dir: Path
    rows: list[dict[str, Any]]
    motions: list[dict[str, Any]]
    problems: list[str] = field(default_factory=list)
    computed: dict[str, int] = field(default_factory=dict)
    reused: dict[str, int] = field(default_factory=dict)
    wall_s: float = 0.0

    @property
    def exit_code(self) -> int:
        """0 when every check holds, 3 when something was skipped or failed."""
        return 3 if self.problems else 0


def items_of(points: Sequence[SweepPoint], out: str | Path) -> list[WorkItem]:
    """One :class:`WorkItem` per motion and sweep point."""
    items = []
    for pt in points:
        c = pt.campaign
        variants = [(m, False) for m in c.motions]
        variants += [(m, True) for m in c.motions if m.shaped]
        for m, shape in variants:
            items.append(
                WorkItem(
                    point=pt.index,
                    swept=dict(pt.values),
                    motion=f"{m.name}+shaped" if shape else m.name,
                    robot=c.robot,
                    tool_offset=tuple(c.tool_offset),
                    radius=c.radius,
                    fill_height=c.fill_height,
                    models=c.models,
                    backend=c.backend,
                    safety_factor=c.safety_factor,
                    move_duration=c.move_duration,
                    settle=c.settle,
                    residual_factor=c.residual_factor,
                    window_factor=c.window_factor,
                    ee_csv=str(m.ee_csv) if m.ee_csv else None,
                    family=m.family,
                    params=dict(m.params),
                    start_q=tuple(m.start_q),
                    # the measurement and the videos belong to the motion as given
                    measured=str(m.measured) if m.measured and not shape else None,
                    videos={} if shape else {k: str(v) for k, v in m.videos.items()},
                    film=m.film and not shape,
                    overrun=c.overrun,
                    shape=shape,
                    out=str(Path(out).resolve()),
                )
            )
    return items


# ----------------------------------------------------------------------------- tasks
# Module-level functions, so that Dask pickles them by reference.


def _task_plan(item: WorkItem) -> dict[str, Any]:
    store = Store(item.out)
    meta = plan_item(item, store)
    return {"plan": meta, "computed": store.computed, "reused": store.reused}


def _task_execute(
    item: WorkItem, planned: dict[str, Any], allow: bool = True, force: bool = False
) -> dict[str, Any]:
    store = Store(item.out)
    meta = execute_item(item, planned["plan"], store, allow=allow, force=force)
    return {
        "plan": planned["plan"],
        "execute": meta,
        "computed": _add(planned["computed"], store.computed),
        "reused": _add(planned["reused"], store.reused),
    }


def _task_analyse(item: WorkItem, done: dict[str, Any]) -> dict[str, Any]:
    store = Store(item.out)
    res = analyse_item(item, done["plan"], done["execute"], store)
    return {
        **done,
        "analysis": res,
        "computed": _add(done["computed"], store.computed),
        "reused": _add(done["reused"], store.reused),
    }


def _task_all(item: WorkItem) -> dict[str, Any]:
    return _task_analyse(item, _task_execute(item, _task_plan(item)))


def _task_chunk(items: list[WorkItem]) -> list[dict[str, Any]]:
    return [_task_all(it) for it in items]


def _add(a: dict[str, int], b: dict[str, int]) -> dict[str, int]:
    out = dict(a)
    for k, v in b.items():
        out[k] = out.get(k, 0) + v
    return out


# ----------------------------------------------------------------------------- engine


class _Progress:
    """The campaign's bar over all stages (the one :func:`sloshlab._progress.progress_bar`)."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = progress_bar(total, "campaign", unit="stage", enabled=enabled)

    def update(self, n: int = 1, label: str = "") -> None:
        """Advance by ``n`` stages, showing ``label``."""
        if label:
            self.bar.set_postfix_str(label)
        self.bar.update(n)

    def close(self) -> None:
        """Remove the bar."""
        self.bar.close()


def _ledger_path(out: Path) -> Path:
    return out / "executed.json"


def _run_serial_robot(
    items: list[WorkItem],
    planned: list[dict[str, Any]],
    out: Path,
    rerun: set[str],
    bar: _Progress,
    stop: Any,
) -> list[dict[str, Any]]:
    """Run the robot stage on ros1/dds: here, one motion at a time, never twice."""
    ledger_file = _ledger_path(out)
    ledger: dict[str, str] = (
        json.loads(ledger_file.read_text()) if ledger_file.is_file() else {}
    )
    done = []
    for item, pl in zip(items, planned, strict=True):
        if stop.requested:
            done.append(
                {
                    **pl,
                    "execute": {"status": "skipped", "reason": "stopped by a signal"},
                }
            )
            continue
        key = executed_key(item, pl["plan"])
        force = item.motion in rerun or item.label in rerun
        # a stored execution is reused whatever the ledger says; without one, a motion
        # the ledger lists is never executed again unless asked (--rerun)
        allow = force or item.label not in ledger
        res = _task_execute(item, pl, allow=allow, force=force)
        if res["execute"].get("status") == "ok":
            ledger[item.label] = key
            atomic_write_text(ledger_file, json.dumps(ledger, indent=1, sort_keys=True))
        done.append(res)
        bar.update(1, item.label)
    return done


def _connect(workers: int | None, scheduler: str | None) -> Any:
    from sloshlab._optional import require

    dist: Any = require(
        "distributed", extra="campaign", purpose="sloshlab run --workers/--scheduler"
    )
    if scheduler:
        try:
            return dist.Client(scheduler, timeout=10)
        except OSError as err:
            msg = (
                f"--scheduler {scheduler}: cannot connect to the Dask scheduler ({err})"
            )
            raise ConfigError(msg) from err
    cluster = dist.LocalCluster(
        n_workers=int(workers or 1),
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        host="127.0.0.1",
    )
    return dist.Client(cluster)


def dask_client(workers: int | None = None, scheduler: str | None = None) -> Any:
    """Return a Dask client made as ``sloshlab run --workers N | --scheduler ADDR`` does.

    With ``scheduler`` (``tcp://host:port``) it connects to that cluster; otherwise it
    starts a local cluster of ``workers`` one-thread processes on 127.0.0.1, which the
    caller closes after the client (``client.cluster.close()``). Used by ``sloshlab
    optimize --sweep`` too.

    Raises
    ------
    ConfigError
        The scheduler cannot be reached.
    MissingDependencyError
        The ``campaign`` extra (``distributed``) is not installed.
    """
    return _connect(workers, scheduler)


def _run_items(
    items: list[WorkItem],
    out: Path,
    *,
    workers: int | None,
    scheduler: str | None,
    rerun: set[str],
    progress: bool,
    stop: Any,
) -> list[dict[str, Any]]:
    robot_backend = bool(items) and items[0].backend in ("ros1", "dds")
    n = len(items)
    bar = _Progress(3 * n, progress)
    try:
        if workers is None and scheduler is None:
            results: list[dict[str, Any]] = []
            if robot_backend:
                planned = []
                for it in items:
                    planned.append(_task_plan(it))
                    bar.update(1, it.label)
                executed = _run_serial_robot(items, planned, out, rerun, bar, stop)
                for it, ex in zip(items, executed, strict=True):
                    results.append(_task_analyse(it, ex))
                    bar.update(1, it.label)
                return results
            for it in items:
                if stop.requested:
                    break
                r = _task_plan(it)
                bar.update(1, it.label)
                r = _task_execute(it, r)
                bar.update(1, it.label)
                results.append(_task_analyse(it, r))
                bar.update(1, it.label)
            return results
        client = _connect(workers, scheduler)
        try:
            import importlib

            as_completed: Any = importlib.import_module("distributed").as_completed

            if robot_backend:
                pf = client.map(_task_plan, items, pure=False)
                planned = client.gather(pf)
                bar.update(n)
                executed = _run_serial_robot(items, planned, out, rerun, bar, stop)
                futs = client.map(_task_analyse, items, executed, pure=False)
                for _ in as_completed(futs):
                    bar.update(1)
                return list(client.gather(futs))
            # sim: the whole chain of each motion on a worker (no robot involved), in
            # chunks of consecutive items (a few per worker slot: fewer round trips, and
            # the points of one motion share its model input in the worker's cache)
            slots = max(1, sum(client.nthreads().values()))
            size = max(1, min(16, n // (4 * slots)))
            chunks = [items[i : i + size] for i in range(0, n, size)]
            futs = [client.submit(_task_chunk, c, pure=False) for c in chunks]
            sizes = {f.key: len(c) for f, c in zip(futs, chunks, strict=True)}
            for f in as_completed(futs):
                bar.update(3 * sizes[f.key])
            return [r for chunk in client.gather(futs) for r in chunk]
        finally:
            client.close()
            if scheduler is None:
                cluster = getattr(client, "cluster", None)
                if cluster is not None:
                    cluster.close()
    finally:
        bar.close()


# ----------------------------------------------------------------------------- outputs


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def _write_results(path: Path, rows: list[dict[str, Any]], swept: list[str]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = [*RESULT_COLUMNS, *swept, *_EXTRA_COLUMNS]
    w.writerow(cols)
    for r in rows:
        w.writerow([_fmt(r.get(c, "")) for c in cols])
    atomic_write_text(path, buf.getvalue())


def _write_motions(path: Path, motions: list[dict[str, Any]]) -> None:
    cols = [
        "point",
        "motion",
        "plan_status",
        "worst_speed_ratio_vmax",
        "warnings",
        "failures",
        "execute_status",
        "move_duration_s",
        "tracking_max_joint_rad",
        "tracking_max_tcp_m",
        "overruns",
        "film_rms_mm",
        "film_sync_error_ms",
        "log",
    ]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for m in motions:
        p, e, f = m["plan"], m["execute"], m.get("film") or {}
        w.writerow(
            [
                m["point"],
                m["motion"],
                p.get("status", ""),
                _fmt(float(p.get("worst_speed_ratio", math.nan))),
                len(p.get("warnings", [])),
                "; ".join(p.get("failures", [])[:2]),
                e.get("status", ""),
                _fmt(float(e.get("move_duration_s", math.nan))),
                _fmt(float(e.get("tracking_max_joint_rad", math.nan))),
                _fmt(float(e.get("tracking_max_tcp_m", math.nan))),
                e.get("overruns", ""),
                _fmt(1e3 * float(f.get("measurement_rms_m", math.nan))),
                _fmt(1e3 * float(f.get("sync_error_s", math.nan))),
                e.get("log", ""),
            ]
        )
    atomic_write_text(path, buf.getvalue())


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    import sloshlab

    out = {"sloshlab": sloshlab.__version__}
    for pkg in (
        "numpy",
        "scipy",
        "mujoco",
        "dask",
        "distributed",
        "opencv-python-headless",
    ):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            continue
    return out


def run_campaign(
    campaign: str | Path | tuple[Campaign, list[SweepPoint]],
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    rerun: Sequence[str] = (),
    progress: bool = False,
    report: bool = True,
    log: Callable[[str], None] = lambda s: None,
) -> CampaignResult:
    """Run every motion of a campaign through every stage (resumable).

    Parameters
    ----------
    campaign : str or Path, or (Campaign, points)
        The campaign file (or an already loaded one, see :func:`load_campaign`).
    out_dir : str or Path
        Output folder (see the module docstring); a second run in the same folder
        reuses every stage result that is still valid.
    workers : int, optional
        Start a local Dask cluster with this many worker processes.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``).
    rerun : sequence of str
        Motions to execute again on a robot backend.
    progress : bool
        Show a progress bar over the whole campaign.
    report : bool
        Write ``report.html`` (with figures where matplotlib is installed).
    log : callable
        Receives one line per phase.

    Returns
    -------
    CampaignResult

    Raises
    ------
    ConfigError
        An invalid campaign (the key path named) or bad options.
    """
    from sloshlab._signals import stop_signals

    t0 = time.perf_counter()
    if workers is not None and scheduler is not None:
        msg = "give --workers N or --scheduler ADDRESS, not both"
        raise ConfigError(msg)
    if workers is not None and workers < 1:
        msg = f"--workers must be >= 1, got {workers}"
        raise ConfigError(msg)
    camp, points = (
        load_campaign(campaign) if isinstance(campaign, (str, Path)) else campaign
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    items = items_of(points, out)
    swept = list(points[0].values) if points else []
    resolved = {
        "campaign": camp.raw,
        "file": str(camp.path) if camp.path else None,
        "points": len(points),
        "motions": len(items),
        "versions": _versions(),
        "resolved": {
            "robot": camp.robot,
            "tool_offset_m": list(camp.tool_offset),
            "container": {"radius_m": camp.radius, "fill_height_m": camp.fill_height},
            "models": list(camp.models),
            "backend": camp.backend,
            "safety_factor": camp.safety_factor,
            "motions": {
                m.name: {
                    "start_q_rad": list(m.start_q),
                    "ee_csv": str(m.ee_csv) if m.ee_csv else None,
                    "family": m.family,
                    "params": m.params,
                }
                for m in camp.motions
            },
        },
    }
    atomic_write_text(
        out / "campaign.resolved.json", json.dumps(resolved, indent=1, default=str)
    )
    where = (
        f"a Dask cluster at {scheduler}"
        if scheduler
        else f"a local Dask cluster of {workers} workers"
        if workers
        else "this process"
    )
    log(
        f"{camp.name}: {len(items)} motion runs ({len(points)} sweep points x "
        f"{len(camp.motions)} motions), {len(camp.models)} models, backend {camp.backend}, "
        f"on {where}"
    )

    def on_stop(request: Any) -> None:
        # a motion streaming now decelerates to rest along its path (then the run
        # stops); otherwise stop at once: every finished stage is on disk
        from sloshlab.campaign.stages import active_streamer

        st = active_streamer()
        if st is None:
            raise KeyboardInterrupt
        st.cancel(f"stopped by {request.name}")

    try:
        with stop_signals(on_stop) as stop:
            done = _run_items(
                items,
                out,
                workers=workers,
                scheduler=scheduler,
                rerun=set(rerun),
                progress=progress,
                stop=stop,
            )
    except KeyboardInterrupt:
        log("interrupted: every finished stage is on disk; run again to resume")
        if stop.signum is not None and stop.signum != signal.SIGINT:
            # hand the signal to the caller's handler (the CLI exits 128 + signum)
            signal.raise_signal(stop.signum)
        raise
    rows: list[dict[str, Any]] = []
    motions: list[dict[str, Any]] = []
    computed: dict[str, int] = {}
    reused: dict[str, int] = {}
    problems: list[str] = []
    for it, d in zip(items, done, strict=False):
        rows.extend(d["analysis"]["rows"])
        computed = _add(computed, d["computed"])
        reused = _add(reused, d["reused"])
        motions.append(
            {
                "point": it.point,
                "motion": it.motion,
                "label": it.label,
                "plan": d["plan"],
                "execute": d["execute"],
                "film": d["analysis"].get("film"),
                "swept": it.swept,
            }
        )
    if len(done) < len(items):
        problems.append(f"{len(items) - len(done)} motion runs were not done (stopped)")
    for m, d in zip(motions, done, strict=False):
        p, e = m["plan"], m["execute"]
        if p["status"] != "ok":
            problems.append(
                f"{m['label']}: {p['status']}: {'; '.join(p['failures'][:1])}"
            )
        elif e.get("status") != "ok":
            problems.append(f"{m['label']}: {e.get('status')}: {e.get('reason', '')}")
        else:
            problems.extend(
                f"{m['label']} / {r['model']}: {r['status']}: {r['detail']}"
                for r in d["analysis"]["rows"]
                if r["status"] != "ok"
            )
    _write_results(out / "results.csv", rows, swept)
    _write_motions(out / "motions.csv", motions)
    result = CampaignResult(out, rows, motions, problems, computed, reused)
    if report:
        from sloshlab.campaign.report import write_campaign_report

        write_campaign_report(out, camp, result, swept)
    result.wall_s = time.perf_counter() - t0
    atomic_write_text(
        out / "run.json",
        json.dumps(
            {
                "computed": computed,
                "reused": reused,
                "problems": problems,
                "exit_code": result.exit_code,
                "wall_s": result.wall_s,
            },
            indent=1,
            sort_keys=True,
        ),
    )
    return result
