"""The virtual experiment of an optimised motion: a campaign file, and its verdict.

``sloshlab optimize ... --verify`` checks the optimiser's prediction the way the lab
checks a motion: the motion is executed on the simulated robot (the campaign's ``sim``
backend: the MuJoCo arm driven through the :class:`~sloshlab.execution.Streamer`),
filmed by both synthetic cameras over the virtual liquid (the multimode reference
predicted from the *achieved* joints), and the videos are measured with
:func:`sloshlab.vision.measure_experiment`. The renderer films one container at the
tool, so the filmed container is the one closest to its limit (smallest
``eta_lim - peak`` under the reference model), and the test motion is that
container's own path: its frame ``tcp2world @ Translation(position)`` relative to its
start pose, with the tool offset moved to the container.

A tilted motion (``--tilt``) is filmed as it is: the cameras ride on the support, so
the film is in the container frame and the measured height is the wall height along
the container axis from the rest plane, as the models' ``eta``. That rest plane is the
liquid of the first frames; it is perpendicular to the axis only if the container
starts upright, so a start tilted by more than :data:`START_TILT_MAX_HEIGHT` of level
height is refused (the measured peak would be off by up to ``R tan psi0``).

This module only writes the campaign (plain data, ``DIR/verify/campaign.yaml`` and the
container's EE file) and judges the numbers; the package may not import
:mod:`sloshlab.campaign` or :mod:`sloshlab.vision` (``docs/architecture.md``), so the
command line runs the campaign (:func:`sloshlab.campaign.run_campaign`) and the
measurement, and hands their numbers to :func:`verdict`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.design.optimize import DesignResult
from sloshlab.errors import ConfigError
from sloshlab.sloshing.tray import Tray

__all__ = [
    "REFERENCE_MODEL",
    "START_TILT_MAX_HEIGHT",
    "TRACKING_TCP_MAX",
    "VERIFY_MOTION",
    "filmed_container",
    "verdict",
    "write_verification_campaign",
]

#: The model of the virtual liquid the campaign films (``campaign`` film stage).
REFERENCE_MODEL = "multimode"
#: Name of the test motion in the verification campaign.
VERIFY_MOTION = "optimum"
#: Largest static height ``R tan psi0`` [m] a tilted start may show: the film's rest plane
#: is the first frames' level liquid, the prediction's is perpendicular to the axis.
START_TILT_MAX_HEIGHT = 1e-4
#: Largest TCP tracking error [m] of the simulated arm for "executed as planned": beyond
#: it the filmed liquid is another motion's (the arm, not the optimum, is being judged).
TRACKING_TCP_MAX = 1e-3


def filmed_container(result: DesignResult) -> int:
    """Index of the container closest to its limit (the one the renderer films).

    The margin ``eta_lim - peak`` is taken under the reference model (multimode) when
    the result has it, else under the optimisation model.

    Returns
    -------
    int
        Container index (ties: the first).
    """
    model = (
        REFERENCE_MODEL
        if REFERENCE_MODEL in result.predictions
        else result.options.model
    )
    peaks = result.predictions[model].peaks
    return int(np.argmin(result.eta_lim - peaks))


def write_verification_campaign(
    out: str | Path,
    result: DesignResult,
    tray: Tray,
    robot: str,
    *,
    container: int | None = None,
    move_duration: float = 1.5,
) -> tuple[Path, int]:
    """Write the campaign that executes, films and measures the optimised motion.

    Parameters
    ----------
    out : str or Path
        Folder (created) for ``campaign.yaml`` and ``ee_<container>.csv``.
    result : DesignResult
        The optimised motion.
    tray : Tray
        Its containers.
    robot : str
        Robot name (``smartsix``, ``racer5``).
    container : int, optional
        Container to film (default: :func:`filmed_container`).
    move_duration : float, optional
        Requested duration of the campaign's joint moves to and from the start [s].

    Returns
    -------
    tuple of (Path, int)
        The campaign file and the filmed container's index.

    Raises
    ------
    ConfigError
        ``container`` out of range, or the filmed container starts tilted (its level
        rest surface would show more than :data:`START_TILT_MAX_HEIGHT` at the wall).
    """
    from sloshlab._optional import require
    from sloshlab.design.report import _relative_pose
    from sloshlab.trajectory.io import write_ee_csv

    n_c = len(tray.containers)
    k = filmed_container(result) if container is None else int(container)
    if not 0 <= k < n_c:
        msg = f"--verify: container index {k} out of range (the tray has {n_c})"
        raise ConfigError(msg)
    tc = tray.containers[k]
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    shift = np.eye(4)
    shift[:3, 3] = tc.position
    _check_upright_start(result.tcp2world[0] @ shift, tc.name, tc.container.radius)
    ee = d / f"ee_{tc.name}.csv"
    t = result.t - result.t[0]
    # the lab's relative convention (positions in base axes from the start, rotations
    # in the start frame), the one ee.csv and the campaign's path solver use
    rel = _relative_pose(result.tcp2world @ shift)
    write_ee_csv(ee, t, rel, layout="headed")
    opts = result.options
    offset = [float(a + b) for a, b in zip(tray.tool_offset, tc.position, strict=True)]
    models = [opts.model, *(m for m in opts.check_models if m != opts.model)]
    if REFERENCE_MODEL not in models:
        models.append(REFERENCE_MODEL)
    campaign = {
        "name": f"verify-{tc.name}",
        "robot": robot,
        "tool_offset_m": offset,
        "container": {
            "radius_m": float(tc.container.radius),
            "fill_height_m": float(tc.container.fill_height),
        },
        "models": models,
        "backend": "sim",
        "safety_factor": float(opts.speed_factor),
        "move_duration_s": float(move_duration),
        "settle_s": float(opts.settle),
        "motions": [
            {
                "name": VERIFY_MOTION,
                "ee_csv": ee.name,
                "start_q_rad": [float(v) for v in result.q[0]],
                "film": True,
            }
        ],
    }
    yaml: Any = require("yaml", extra="design", purpose="sloshlab optimize --verify")
    path = d / "campaign.yaml"
    header = (
        "# Written by `sloshlab optimize --verify`: the optimised motion of container "
        f"{tc.name},\n# executed on the simulated arm, filmed and measured "
        "(`sloshlab run` on this file).\n"
    )
    path.write_text(header + yaml.safe_dump(campaign, sort_keys=False), "utf-8")
    return path, k


def verdict(
    result: DesignResult,
    tray: Tray,
    container: int,
    *,
    measured_peak: float,
    measured_u: float,
    rows: Sequence[Mapping[str, Any]],
    film: Mapping[str, Any] | None = None,
    execute: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Judge the virtual experiment of one container.

    Parameters
    ----------
    result : DesignResult
        The optimised motion.
    tray : Tray
        Its containers.
    container : int
        The filmed container's index.
    measured_peak : float
        Peak of the measured height [m].
    measured_u : float
        Standard uncertainty ``eta_u`` of the measured peak [m].
    rows : sequence of mapping
        The campaign's result rows of the motion (``model``, ``peak_pred_mm`` from the
        achieved joints, ``peak_measured_mm``, ``E_pct``, ``status``).
    film : mapping, optional
        The campaign's film record (``measurement_rms_m``, ``sync_error_s``, ...).
    execute : mapping, optional
        The campaign's execute record (``tracking_max_joint_rad``,
        ``tracking_max_tcp_m``).

    Returns
    -------
    dict
        ``container``, ``eta_lim_mm``, ``measured_peak_mm``, ``eta_u_mm``,
        ``within_limit`` (measured peak <= eta_lim), ``within_limit_with_u``
        (peak + 2 eta_u <= eta_lim), ``reference_within_limit`` (the filmed liquid, the
        multimode prediction from the achieved joints, <= eta_lim), ``predicted_mm`` (the optimiser's prediction of this
        container per model), ``achieved`` (per model: the prediction from the
        simulated arm's achieved joints and its error against the measurement, E %),
        ``measurement_rms_mm`` (measured vs rendered liquid); with ``execute``,
        ``tracking_max_joint_rad``, ``tracking_max_tcp_mm`` and ``executed_as_planned``
        (TCP tracking error <= :data:`TRACKING_TCP_MAX`).

    Raises
    ------
    ConfigError
        A non-finite or negative measurement (never a silent verdict on NaN).
    """
    if not (math.isfinite(measured_peak) and math.isfinite(measured_u)):
        msg = (
            f"--verify: the measured peak ({measured_peak}) or its uncertainty "
            f"({measured_u}) is not finite; the videos gave no usable height"
        )
        raise ConfigError(msg)
    if measured_u < 0:
        msg = f"--verify: eta_u = {measured_u} m < 0"
        raise ConfigError(msg)
    tc = tray.containers[container]
    lim = float(result.eta_lim[container])
    achieved = {
        str(r["model"]): {
            "status": r.get("status"),
            "peak_pred_mm": _num(r.get("peak_pred_mm")),
            "peak_measured_mm": _num(r.get("peak_measured_mm")),
            "E_pct": _num(r.get("E_pct")),
        }
        for r in rows
    }
    worst = filmed_container(result)
    filmed = (
        f"closest to its limit under {REFERENCE_MODEL} (the renderer films one "
        "container)"
        if container == worst
        else f"chosen (--verify-container); the closest to its limit is "
        f"{tray.containers[worst].name}"
    )
    out: dict[str, Any] = {
        "container": tc.name,
        "filmed": filmed,
        "eta_lim_mm": lim * 1e3,
        "measured_peak_mm": measured_peak * 1e3,
        "eta_u_mm": measured_u * 1e3,
        "within_limit": measured_peak <= lim,
        "within_limit_with_u": measured_peak + 2 * measured_u <= lim,
        "predicted_mm": {
            m: float(p.peaks[container]) * 1e3 for m, p in result.predictions.items()
        },
        "achieved": achieved,
    }
    ref = achieved.get(REFERENCE_MODEL, {}).get("peak_pred_mm")
    # the rendered liquid itself (the reference from the achieved joints) vs the limit:
    # tells the arm's execution apart from the vision's measurement error
    out["reference_within_limit"] = None if ref is None else ref <= lim * 1e3
    if film is not None and film.get("measurement_rms_m") is not None:
        out["measurement_rms_mm"] = float(film["measurement_rms_m"]) * 1e3
        out["sync_error_s"] = _num(film.get("sync_error_s"))
    if execute is not None:
        tcp = _num(execute.get("tracking_max_tcp_m"))
        out["tracking_max_joint_rad"] = _num(execute.get("tracking_max_joint_rad"))
        out["tracking_max_tcp_mm"] = None if tcp is None else tcp * 1e3
        out["executed_as_planned"] = None if tcp is None else tcp <= TRACKING_TCP_MAX
    return out


def _check_upright_start(pose: NDArray[np.float64], name: str, radius: float) -> None:
    """Refuse a filmed container whose start pose is not upright (module docstring)."""
    cos_psi = float(np.clip(pose[2, 2], -1.0, 1.0))
    psi = math.acos(cos_psi)
    height = radius * math.tan(psi) if cos_psi > 0 else math.inf
    if height > START_TILT_MAX_HEIGHT:
        msg = (
            f"--verify: container {name} starts tilted by {math.degrees(psi):.2f} deg "
            f"(its level liquid stands {height * 1e3:.2f} mm higher on one side of the "
            "wall). The film measures from the liquid of its first frames, the models "
            "from the plane perpendicular to the container axis, so the measured and "
            f"predicted peaks would differ by up to that much (the check allows "
            f"{START_TILT_MAX_HEIGHT * 1e3:.2f} mm): start the path with the container "
            "upright (a tilt during the motion, --tilt, is filmed as it is)"
        )
        raise ConfigError(msg)


def _num(v: Any) -> float | None:
    """Return a finite float, or None (JSON has no NaN)."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None
