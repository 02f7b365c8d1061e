"""Lazy import of optional dependencies with an error that names the extra."""

from __future__ import annotations

import importlib
from types import ModuleType

from sloshlab.errors import MissingDependencyError

__all__ = ["require"]


def require(module: str, *, extra: str, purpose: str = "sloshlab") -> ModuleType:
    """Import an optional module or raise a helpful error.

    Parameters
    ----------
    module : str
        Dotted module name, e.g. ``"mujoco"`` or ``"cv2"``.
    extra : str
        Name of the sloshlab extra that installs it, e.g. ``"sim"``.
    purpose : str, optional
        What needs it, used in the message (e.g. ``"sloshlab.simulation"``).

    Returns
    -------
    module : ModuleType
        The imported module.

    Raises
    ------
    MissingDependencyError
        If the module cannot be imported.
    """
    try:
        return importlib.import_module(module)
    except ImportError as err:
        top = module.split(".")[0]
        msg = f'{purpose} needs {top!r}; pip install "sloshlab[{extra}]"'
        raise MissingDependencyError(msg) from err
