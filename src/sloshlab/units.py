"""Unit conversions used only at I/O edges (CLI, file formats, controllers)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

__all__ = ["deg2rad", "m2mm", "mm2m", "rad2deg"]


def deg2rad(angle_deg: npt.ArrayLike) -> NDArray[np.float64]:
    """Convert degrees to radians."""
    return np.deg2rad(np.asarray(angle_deg, dtype=np.float64))


def rad2deg(angle: npt.ArrayLike) -> NDArray[np.float64]:
    """Convert radians to degrees."""
    return np.rad2deg(np.asarray(angle, dtype=np.float64))


def mm2m(length_mm: npt.ArrayLike) -> NDArray[np.float64]:
    """Convert millimetres to metres."""
    return np.asarray(length_mm, dtype=np.float64) * 1e-3


def m2mm(length: npt.ArrayLike) -> NDArray[np.float64]:
    """Convert metres to millimetres."""
    return np.asarray(length, dtype=np.float64) * 1e3
