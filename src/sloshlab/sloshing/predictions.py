"""Several models on one motion, and the prediction CSV (``sloshlab predict -o``).

:func:`predict_models` runs a list of models on one motion, keeping the others when
one fails (a model outside its validity, e.g. PZY near its gimbal singularity, must not
take the rest down); :func:`prediction_columns` and :func:`write_predictions` lay the
results out as the prediction CSV: ``t`` [s], then per model ``eta`` [m],
``direction_rad`` [rad] and the model's extra outputs [m], suffixed ``_<MODEL>`` when
there are several models (the layout :func:`sloshlab.analysis.read_model_series_csv`
reads back). A failed model's columns are written empty (NaN).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.errors import ConfigError, SimulationError
from sloshlab.sloshing._specs import MODEL_NAMES
from sloshlab.sloshing.container import Container
from sloshlab.sloshing.motion import ContainerMotion
from sloshlab.sloshing.predict import SloshResult, predict
from sloshlab.tables import write_table

__all__ = [
    "ModelPredictions",
    "prediction_columns",
    "predict_models",
    "write_predictions",
]


@dataclass(frozen=True)
class ModelPredictions:
    """The predictions of several models on one motion.

    Attributes
    ----------
    names : tuple of str
        The models asked for, in order.
    results : dict of str to SloshResult
        The models that ran.
    failed : dict of str to str
        The models that failed, with the reason.
    warnings : tuple of str
        Warnings the models raised (``model: message``), in order.
    """

    names: tuple[str, ...]
    results: dict[str, SloshResult]
    failed: dict[str, str] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()


def predict_models(
    motion: ContainerMotion,
    container: Container,
    names: Sequence[str],
    *,
    options: Mapping[str, Any] | None = None,
    n_modes: int | None = None,
) -> ModelPredictions:
    """Predict ``motion`` with each of the models ``names``.

    Parameters
    ----------
    motion : ContainerMotion
        Model inputs.
    container : Container
        Container and liquid.
    names : sequence of str
        Model names, each one of :data:`~sloshlab.sloshing.MODEL_NAMES`.
    options : mapping, optional
        Keyword arguments of :func:`~sloshlab.sloshing.predict` for every model.
    n_modes : int, optional
        Modes of ``multimode`` (given to that model only).

    Returns
    -------
    ModelPredictions

    Raises
    ------
    ConfigError
        An unknown model name or a bad option.
    SimulationError
        When the only model asked for fails, or every model fails.
    """
    for name in names:
        if name not in MODEL_NAMES:
            msg = f"unknown model {name!r}; choose 'all' or one of: {', '.join(MODEL_NAMES)}"
            raise ConfigError(msg)
    results: dict[str, SloshResult] = {}
    failed: dict[str, str] = {}
    said: list[str] = []
    for name in names:
        opts = dict(options or {})
        if name == "multimode" and n_modes is not None:
            opts["n_modes"] = n_modes
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                results[name] = predict(motion, container, name, **opts)
            said.extend(str(w.message) for w in caught)
        except SimulationError as err:
            if len(names) == 1:
                raise
            failed[name] = str(err)
    if not results:
        msg = "every model failed: " + "; ".join(failed.values())
        raise SimulationError(msg)
    return ModelPredictions(tuple(names), results, failed, tuple(said))


def prediction_columns(
    predictions: ModelPredictions,
) -> dict[str, NDArray[np.float64]]:
    """Lay the predictions out as named columns (the prediction CSV's layout)."""
    names = predictions.names
    t_out = next(iter(predictions.results.values())).t
    columns: dict[str, NDArray[np.float64]] = {"t": t_out}
    for name in names:
        suffix = "" if len(names) == 1 else f"_{name}"
        res = predictions.results.get(name)
        if res is None:
            columns[f"eta{suffix}"] = np.full(t_out.shape, np.nan)
            columns[f"direction_rad{suffix}"] = np.full(t_out.shape, np.nan)
            continue
        columns[f"eta{suffix}"] = res.eta
        columns[f"direction_rad{suffix}"] = res.direction
        for key, value in res.extra.items():
            columns[f"{key}{suffix}"] = value
    return columns


def write_predictions(
    path: str | Path, predictions: ModelPredictions
) -> tuple[Path, int, int]:
    """Write the prediction CSV (``%.9g``, ``,``-separated, one header line).

    Returns
    -------
    path : Path
        The file written.
    n_rows, n_columns : int
        Its size.

    Raises
    ------
    DataFileError
        The file cannot be written.
    """
    columns = prediction_columns(predictions)
    out = write_table(path, columns)
    return out, len(columns["t"]), len(columns)
