"""Anti-sloshing motion design: the fastest motion along a path under a sloshing limit.

See :mod:`sloshlab.design.optimize` (``optimize_motion``, ``DesignPath``,
``DesignOptions``), :mod:`sloshlab.design.ocp` (the optimal-control law and the
rigid-body bound) and :mod:`sloshlab.sloshing.tray` for the containers.
"""

from sloshlab.design.ocp import KnotLaw, rigid_body_bound
from sloshlab.design.optimize import (
    Candidate,
    DesignOptions,
    DesignPath,
    DesignResult,
    evaluate_candidates,
    optimize_motion,
    robustness_sweep,
)

__all__ = [
    "Candidate",
    "DesignOptions",
    "DesignPath",
    "DesignResult",
    "KnotLaw",
    "evaluate_candidates",
    "optimize_motion",
    "rigid_body_bound",
    "robustness_sweep",
]
