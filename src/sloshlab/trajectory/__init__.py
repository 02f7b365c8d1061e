"""Trajectory generation: FIR motion laws, test-motion families, joint moves, shaping.

Main entry points
-----------------
FIR generator (thesis §2.3): :func:`fir_trajectory` (batch, rest-to-rest),
:func:`fir_filter` (batch, any reference), :class:`FirStreamer` (online, one sample per
call), :func:`fir_via_points` (multi-segment by superposition), :func:`design_fir` /
:func:`fir_time_constants` (Biagiotti–Melchiorri time constants from limits and
frequencies), :func:`trapezoidal_time_constants`, :func:`spline_time_constants`.

Test motions (:class:`Motion`: ``t``, ``pose`` (n, 7), exact linear/angular velocity and
acceleration, ``yaw`` and ``tilt`` series, ``start_configuration``):
:func:`rotdec`, :func:`translrotdec`, :func:`lemniscate`, :func:`tilting`,
:func:`matrix_motion` (``"RD_2D_0.3m_6.3s_720deg"`` ...), :func:`matrix_le`,
:func:`matrix_rd`, :func:`matrix_trd`, :func:`thesis_family_motions` (the 14 thesis
motions keyed by lab file name) and :func:`ee_trajectory` (the §3.2.2 generator).

Joint trajectories: :class:`JointTrajectory` (the one joint type, from
:mod:`sloshlab.joint_trajectory`: ``t``, ``q``, optional ``qd``/``qdd``, ``at(t)``).
Joint moves: :func:`joint_move` (returns a ``JointTrajectory``), :func:`plan_joint_move`
(velocity check with safety factor 2, stretching) and :func:`return_move`, which return
a :class:`PlannedMove` (the trajectory, the requested duration, the check's report).

Shaping (§2.2): :func:`exponential_filter`, :func:`exponential_filter_taps`,
:func:`first_mode`, :func:`shape_motion`, :func:`shape_ee_trajectory`,
:func:`tilt_compensation`, :func:`compensate_orientation`.

CSV I/O: :func:`read_ee_csv`, :func:`write_ee_csv`, :func:`read_joint_csv`,
:func:`write_joint_csv`, :func:`absolute_tcp_poses`.
"""

from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.trajectory.families import (
    Motion,
    ee_trajectory,
    lemniscate,
    matrix_le,
    matrix_motion,
    matrix_rd,
    matrix_trd,
    rotdec,
    thesis_family_motions,
    tilting,
    translrotdec,
)
from sloshlab.trajectory.fir import (
    FirDesign,
    FirStreamer,
    FirTrajectory,
    design_fir,
    fir_filter,
    fir_time_constants,
    fir_trajectory,
    fir_via_points,
    spline_time_constants,
    trapezoidal_time_constants,
)
from sloshlab.trajectory.io import (
    EETrajectory,
    absolute_tcp_poses,
    read_ee_csv,
    read_joint_csv,
    write_ee_csv,
    write_joint_csv,
)
from sloshlab.trajectory.joint import (
    PlannedMove,
    joint_move,
    plan_joint_move,
    return_move,
)
from sloshlab.trajectory.profiles import evaluate_law, law_peaks
from sloshlab.trajectory.sampling import LAWS, sample_law
from sloshlab.trajectory.shaping import (
    compensate_orientation,
    exponential_filter,
    exponential_filter_taps,
    first_mode,
    shape_ee_trajectory,
    shape_motion,
    tilt_compensation,
)

__all__ = [
    "LAWS",
    "EETrajectory",
    "FirDesign",
    "FirStreamer",
    "FirTrajectory",
    "JointTrajectory",
    "Motion",
    "PlannedMove",
    "absolute_tcp_poses",
    "compensate_orientation",
    "design_fir",
    "ee_trajectory",
    "evaluate_law",
    "exponential_filter",
    "exponential_filter_taps",
    "fir_filter",
    "fir_time_constants",
    "fir_trajectory",
    "fir_via_points",
    "first_mode",
    "joint_move",
    "law_peaks",
    "lemniscate",
    "matrix_le",
    "matrix_motion",
    "matrix_rd",
    "matrix_trd",
    "plan_joint_move",
    "read_ee_csv",
    "read_joint_csv",
    "return_move",
    "rotdec",
    "sample_law",
    "shape_ee_trajectory",
    "shape_motion",
    "spline_time_constants",
    "thesis_family_motions",
    "tilt_compensation",
    "tilting",
    "translrotdec",
    "trapezoidal_time_constants",
    "write_ee_csv",
    "write_joint_csv",
]
