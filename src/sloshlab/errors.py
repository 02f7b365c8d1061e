"""Exception hierarchy of sloshlab.

Every error raised on purpose by sloshlab derives from :class:`SloshlabError`. The leaves
also inherit the built-in exception they refine, so ``except ValueError`` keeps working.
Messages say what was expected, what was got and where (file, row, sample, joint).
"""

from __future__ import annotations

__all__ = [
    "BagError",
    "CalibrationError",
    "ConfigError",
    "DataFileError",
    "ExecutionError",
    "IKError",
    "LimitError",
    "MissingDependencyError",
    "RosError",
    "ShapeError",
    "SimulationError",
    "SloshlabError",
]


class SloshlabError(Exception):
    """Base class of all sloshlab errors."""


class ShapeError(SloshlabError, ValueError):
    """An array has the wrong shape, dtype or contains non-finite values."""


class LimitError(SloshlabError, ValueError):
    """A value violates a physical or configured limit (joint range, velocity, ...)."""


class IKError(LimitError):
    """A pose or a path cannot be solved on the arm (unreachable, limits, jump).

    Attributes
    ----------
    index : int or None
        Index of the offending sample of a path, if any.
    time : float or None
        Time of that sample [s], if known.
    reason : str
        Short machine-readable reason: ``"unreachable"``, ``"limits"`` or ``"jump"``.
    """

    def __init__(
        self,
        msg: str,
        *,
        index: int | None = None,
        time: float | None = None,
        reason: str = "",
    ) -> None:
        super().__init__(msg)
        self.index = index
        self.time = time
        self.reason = reason


class ConfigError(SloshlabError, ValueError):
    """A parameter, option or configuration file is invalid."""


class DataFileError(SloshlabError, ValueError):
    """A data file (CSV, YAML, video, ...) cannot be read or breaks a rule.

    The message names the file and, where it applies, the row and column.
    """


class SimulationError(SloshlabError, RuntimeError):
    """An integration or a physics simulation diverged or failed."""


class CalibrationError(SloshlabError, RuntimeError):
    """A camera calibration or a marker detection failed."""


class ExecutionError(SloshlabError, RuntimeError):
    """Executing a trajectory failed or was refused (validation, deadline, watchdog)."""


class BagError(SloshlabError, RuntimeError):
    """An experiment log (MCAP/rosbag) cannot be read or written."""


class RosError(SloshlabError, RuntimeError):
    """The ROS middleware is missing, unreachable or misbehaved."""


class MissingDependencyError(SloshlabError, ImportError):
    """An optional dependency (an extra) is not installed."""
