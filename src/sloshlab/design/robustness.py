"""The robustness sweep of an optimised motion, serial or on any executor's ``map``.

The optimised motion is predicted once more for every liquid variant of the declared
ranges (:class:`~sloshlab.design.optimize.RobustRanges`: the mode-1 frequency ``omega``,
the damping ratio ``zeta`` and the fill height on a 3 x 3 x 3 grid, 26 variants besides
the nominal liquid) and every constraint model. The variants are independent, so they
are cut into chunks of plain, picklable tasks evaluated by a module-level function,
and any ``map(function, tasks)`` can evaluate them: the built-in :func:`map` (serial,
the default), or a Dask client's ``map`` + ``gather``, which is how ``sloshlab
optimize --sweep --workers N | --scheduler ADDRESS`` runs it on the campaign's Dask
machinery. This package may not import :mod:`sloshlab.campaign` (the layering of
``docs/architecture.md``); the command line builds the Dask map there and passes it
in. Each task computes exactly what the serial loop computes, so the rows are
identical, bit for bit, whatever the executor and the chunking.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sloshlab.design.optimize import (
    DesignPath,
    DesignResult,
    RobustRanges,
    _realise,
)
from sloshlab.errors import ConfigError
from sloshlab.sloshing.container import Container
from sloshlab.sloshing.motion import ContainerMotion
from sloshlab.sloshing.tray import Tray, predict_trays, tray_motions_batch

__all__ = ["Mapper", "SweepTask", "robustness_sweep", "sweep_chunk", "sweep_tasks"]

#: ``map(function, tasks)`` returning the results in the order of the tasks.
Mapper = Callable[
    [Callable[["SweepTask"], list[dict[str, Any]]], Sequence["SweepTask"]],
    Iterable[list[dict[str, Any]]],
]


@dataclass(frozen=True, slots=True)
class SweepTask:
    """One chunk of the sweep: some liquid variants of one model (picklable).

    Attributes
    ----------
    model : str
        Sloshing model.
    motions : tuple of ContainerMotion
        The optimised motion of each container (model inputs, SI).
    tray : Tray
        The containers (names and positions; the liquids are replaced by the variants).
    variants : tuple of (str, tuple of Container)
        Variant label and the liquid of every container.
    eta_lim : tuple of float
        Limit per container [m].
    """

    model: str
    motions: tuple[ContainerMotion, ...]
    tray: Tray
    variants: tuple[tuple[str, tuple[Container, ...]], ...]
    eta_lim: tuple[float, ...]


def sweep_chunk(task: SweepTask) -> list[dict[str, Any]]:
    """Evaluate one chunk (module level, so that Dask pickles it by reference).

    Returns
    -------
    list of dict
        One row per variant: ``variant``, ``model``, ``peaks_m`` (per container, [m]),
        ``worst_margin_m`` (min of ``eta_lim - peak`` [m]), ``ok`` (``>= 0``).
    """
    lim = np.asarray(task.eta_lim, dtype=np.float64)
    rows: list[dict[str, Any]] = []
    for label, cs in task.variants:
        pk = predict_trays([task.motions], task.tray, task.model, containers=cs)[
            0
        ].peaks
        worst = float((lim - pk).min())
        rows.append(
            {
                "variant": label,
                "model": task.model,
                "peaks_m": [float(x) for x in pk],
                "worst_margin_m": worst,
                "ok": worst >= 0.0,
            }
        )
    return rows


def sweep_tasks(
    result: DesignResult,
    path: DesignPath,
    tray: Tray,
    ranges: RobustRanges | None = None,
    *,
    models: Sequence[str] | None = None,
    chunk_size: int = 9,
) -> list[SweepTask]:
    """Cut the sweep of ``result`` into tasks of at most ``chunk_size`` variants.

    Parameters
    ----------
    result : DesignResult
        The optimised motion.
    path : DesignPath
        Its path.
    tray : Tray
        Its containers.
    ranges : RobustRanges, optional
        Declared liquid ranges (default: omega +- 5 %, zeta x {0.5, 2}, fill +- 5 %).
    models : sequence of str, optional
        Models to sweep (default: the optimisation and check models).
    chunk_size : int, optional
        Variants per task (>= 1).

    Returns
    -------
    list of SweepTask
        Model-major, variants in the order of :meth:`RobustRanges.variants`.

    Raises
    ------
    ConfigError
        ``chunk_size`` below 1.
    """
    if chunk_size < 1:
        msg = f"chunk_size must be >= 1, got {chunk_size}"
        raise ConfigError(msg)
    rng = ranges or RobustRanges()
    opts = result.options
    mo = _realise(path, [result.candidate], opts, settle=opts.settle, tray=tray)
    ms = tuple(tray_motions_batch(mo.t, mo.tcp2world, tray)[0])
    per = [rng.variants(c.container, full=True) for c in tray.containers]
    variants = tuple(
        (per[0][k][0], tuple(per[i][k][1] for i in range(len(per))))
        for k in range(len(per[0]))
    )
    lim = tuple(float(x) for x in result.eta_lim)
    tasks = []
    for model in models or opts.models:
        for i in range(0, len(variants), chunk_size):
            tasks.append(SweepTask(model, ms, tray, variants[i : i + chunk_size], lim))
    return tasks


def robustness_sweep(
    result: DesignResult,
    path: DesignPath,
    tray: Tray,
    ranges: RobustRanges | None = None,
    *,
    models: Sequence[str] | None = None,
    map_fn: Mapper | None = None,
    chunk_size: int = 9,
) -> list[dict[str, Any]]:
    """Peaks of the optimised motion over the 27-point grid of liquid variants.

    Parameters
    ----------
    result, path, tray, ranges, models, chunk_size
        As :func:`sweep_tasks`.
    map_fn : callable, optional
        ``map_fn(sweep_chunk, tasks)`` returns the chunks' rows in task order. Default:
        the built-in :func:`map` (serial, in this process). A Dask client's
        ``lambda f, xs: client.gather(client.map(f, xs, pure=False))`` runs it on a
        cluster with the same rows.

    Returns
    -------
    list of dict
        One per model and variant (model-major): ``variant``, ``model``, ``peaks_m``
        (per container [m]), ``worst_margin_m`` [m], ``ok``.

    Raises
    ------
    ConfigError
        The executor returned a different number of chunks than it was given.
    """
    tasks = sweep_tasks(
        result, path, tray, ranges, models=models, chunk_size=chunk_size
    )
    mapper: Mapper = map_fn if map_fn is not None else map
    chunks = list(mapper(sweep_chunk, tasks))
    if len(chunks) != len(tasks):
        msg = (
            f"the sweep's executor returned {len(chunks)} chunks for {len(tasks)} tasks"
        )
        raise ConfigError(msg)
    return [row for chunk in chunks for row in chunk]
