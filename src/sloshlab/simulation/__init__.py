"""The embedded robot: MuJoCo simulation and robot descriptions (URDF, xacro, MJCF).

* :func:`build_description` -- the arm, tool and container support as links and joints,
  generated from :mod:`sloshlab.robots` data; ``.to_urdf()``, ``.to_xacro()``,
  ``.to_mjcf()``.
* :class:`RobotSimulator` -- the MuJoCo model, kinematic playback or position servos.
* :class:`CameraRig` -- offscreen rendering of the two support cameras.
* :func:`simulate_joint_trajectory` -- run a joint trajectory, get a
  :class:`SimulationRun` (commanded / achieved joints, container pose, tracking error).
* :func:`dry_run` -- the same, checked against the limits and judged (collision, tracking
  error bound), with its MCAP log, preview video and HTML viewer (``simulate-robot``).

MuJoCo (the ``sim`` extra) is imported only when a simulator is created.
"""

from __future__ import annotations

from typing import Any

from sloshlab.simulation.description import (
    DEFAULT_TOOL,
    RobotDescription,
    build_description,
)
from sloshlab.simulation.support import (
    DEFAULT_SUPPORT,
    GOPRO_HERO8_VIDEO,
    ContainerSupport,
    PinholeCamera,
    SupportCamera,
)

__all__ = [
    "DEFAULT_SUPPORT",
    "DEFAULT_TOOL",
    "GOPRO_HERO8_VIDEO",
    "CameraRig",
    "ContainerSupport",
    "DryRun",
    "PinholeCamera",
    "RobotDescription",
    "RobotSimulator",
    "SimulationRun",
    "SupportCamera",
    "TrackingError",
    "build_description",
    "dry_run",
    "simulate_joint_trajectory",
    "tracking_error",
]

_LAZY = {
    "RobotSimulator": "sloshlab.simulation.physics",
    "CameraRig": "sloshlab.simulation.render",
    "DryRun": "sloshlab.simulation.dryrun",
    "dry_run": "sloshlab.simulation.dryrun",
    "SimulationRun": "sloshlab.simulation.simulate",
    "TrackingError": "sloshlab.simulation.simulate",
    "simulate_joint_trajectory": "sloshlab.simulation.simulate",
    "tracking_error": "sloshlab.simulation.simulate",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    msg = f"module 'sloshlab.simulation' has no attribute {name!r}"
    raise AttributeError(msg)
