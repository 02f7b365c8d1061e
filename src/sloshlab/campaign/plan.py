"""The plan stage of a campaign motion, and the work item every stage takes.

A :class:`WorkItem` is one motion of a campaign with everything a stage needs; the
**plan** stage solves its end-effector trajectory continuously on the arm from the
motion's start configuration and checks it with the test-motion velocity rule (the
list of stages is in :mod:`sloshlab.campaign.stages`).
"""

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.campaign.store import Store, file_digest, stage_key
from sloshlab.errors import SloshlabError

__all__ = ["WorkItem", "ee_motion", "plan_item"]

#: Stream period of every backend [s] (the C4G driver's 500 Hz).
STREAM_DT = 0.002
#: Rest before the test motion, letting the servos settle on the start [s].
PRE_REST = 0.3
#: Safety factor of the generated joint moves (thesis §3.2.2).
MOVE_SAFETY_FACTOR = 2.0


@dataclass(frozen=True, slots=True)
class WorkItem:
    """One motion of one sweep point, as plain data (picklable for Dask).

    Attributes
    ----------
    point : int
        Sweep point index.
    swept : dict
        The swept key values of this point.
    motion : str
        Motion name.
    robot : str
    tool_offset : tuple of float
        [m].
    radius, fill_height : float
        [m].
    models : tuple of str
    backend : str
    safety_factor, move_duration, settle, residual_factor, window_factor : float
    ee_csv : str or None
    family : str or None
    params : dict
    start_q : tuple of float
        [rad].
    measured : str or None
    videos : dict of str to str
    film : bool
    overrun : {"stop", "warn"}
        The streamer's overrun policy.
    shape : bool
        Shape the motion with the exponential filter of the container's first mode.
    out : str
        The campaign's output folder.
    """

    point: int
    swept: dict[str, Any]
    motion: str
    robot: str
    tool_offset: tuple[float, ...]
    radius: float
    fill_height: float
    models: tuple[str, ...]
    backend: str
    safety_factor: float
    move_duration: float
    settle: float
    residual_factor: float
    window_factor: float
    ee_csv: str | None
    family: str | None
    params: dict[str, Any]
    start_q: tuple[float, ...]
    measured: str | None
    videos: dict[str, str] = field(default_factory=dict)
    film: bool = False
    overrun: str = "stop"
    shape: bool = False
    out: str = "."

    @property
    def label(self) -> str:
        """``motion`` or ``motion@point`` in a sweep."""
        return self.motion if not self.swept else f"{self.motion}@{self.point}"

    def plan_inputs(self) -> dict[str, Any]:
        """Everything the plan depends on."""
        src: dict[str, Any] = (
            {"ee_csv": file_digest(self.ee_csv)}
            if self.ee_csv
            else {"family": self.family, "params": self.params}
        )
        if self.shape:
            src["shape"] = (self.radius, self.fill_height)
        return {
            "robot": self.robot,
            "tool": self.tool_offset,
            "start_q": self.start_q,
            "safety_factor": self.safety_factor,
            "motion": src,
        }


# ----------------------------------------------------------------------------- plan


def _tool(item: WorkItem) -> NDArray[np.float64]:
    from sloshlab.robots import Tool

    T: NDArray[np.float64] = Tool.from_offset(tuple(item.tool_offset)).flange2tcp
    return T


def ee_motion(item: WorkItem) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the test motion's EE trajectory ``(t (n,), pose (n, 7))`` relative to the start."""
    t, pose = _ee_motion_unshaped(item)
    if not item.shape:
        return t, pose
    from sloshlab.trajectory import first_mode, shape_ee_trajectory
    from sloshlab.trajectory.io import EETrajectory

    omega, zeta = first_mode(item.radius, item.fill_height)
    shaped = shape_ee_trajectory(EETrajectory(t=t, pose=pose), omega, zeta)
    return shaped.t - shaped.t[0], shaped.pose


def _ee_motion_unshaped(
    item: WorkItem,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    from sloshlab import trajectory as tj
    from sloshlab.trajectory.io import read_ee_csv

    if item.ee_csv:
        ee = read_ee_csv(item.ee_csv)
        return ee.t - ee.t[0], ee.pose
    p = item.params
    fam = item.family
    if fam == "rotdec":
        m = tj.rotdec(
            math.radians(p["theta"]), p["d"], duration=p["duration"], idle=p["idle"]
        )
    elif fam == "translrotdec":
        m = tj.translrotdec(
            math.radians(p["theta"]),
            p["d"],
            ty=p["ty"],
            duration=p["duration"],
            idle=p["idle"],
        )
    elif fam == "lemniscate":
        m = tj.lemniscate(
            p["duration"], size=p["size"], yaw=math.radians(p["yaw"]), idle=p["idle"]
        )
    elif fam == "tilting":
        m = tj.tilting(
            p["duration"], math.radians(p["psi"]), ty=p["ty"], idle=p["idle"]
        )
    else:
        m = tj.matrix_motion(p["name"], idle=p["idle"])
    return m.t, m.pose


def motion_span(
    t: NDArray[np.float64], pose: NDArray[np.float64]
) -> tuple[float, float]:
    """Start and end of the motion [s]: the rest samples around it (as ``validate``)."""
    moved = np.abs(pose - pose[0]).max(axis=1) > 1e-12
    if not moved.any():
        return float(t[0]), float(t[-1])
    first = int(np.argmax(moved))
    settled = np.abs(pose - pose[-1]).max(axis=1) > 1e-12
    last = pose.shape[0] - 1 - int(np.argmax(settled[::-1]))
    return float(t[max(first - 1, 0)]), float(t[min(last + 1, t.shape[0] - 1)])


def check_test_motion(
    robot: Any, t: NDArray[np.float64], q: NDArray[np.float64], safety_factor: float
) -> tuple[bool, list[str], list[str], float]:
    """Apply the test-motion velocity rule (``check_joint_trajectory(..., role="test")``).

    A failure above ``v_max / safety_factor``, a warning above ``v_max / 2`` naming
    joint, sample, time and ratio.

    Returns
    -------
    ok : bool
    failures, warnings : list of str
    worst : float
        Largest ``|q_dot| / v_max`` over joints and samples.
    """
    from sloshlab.robots import check_joint_trajectory

    rep = check_joint_trajectory(robot, t, q, role="test", safety_factor=safety_factor)
    worst = float(np.max(rep.max_speed / robot.velocity_limits))
    return bool(rep.ok), list(rep.failures), list(rep.warnings), worst


def plan_item(item: WorkItem, store: Store | None = None) -> dict[str, Any]:
    """Plan, solve and check one motion (cached). Returns the stage's meta data."""
    store = store or Store(item.out)
    key = stage_key("plan", item.plan_inputs())
    hit = store.load("plan", key)
    if hit is not None:
        return {**hit[0], "key": key}
    from sloshlab.robots import get_robot, solve_relative_tcp_path
    from sloshlab.trajectory.io import EETrajectory

    robot = get_robot(item.robot)
    meta: dict[str, Any] = {
        "motion": item.motion,
        "status": "ok",
        "failures": [],
        "warnings": [],
    }
    arrays: dict[str, NDArray[Any]] = {}
    try:
        t, pose = ee_motion(item)
        span = motion_span(t, pose)
        ee = EETrajectory(t=t, pose=pose)
        jp = solve_relative_tcp_path(
            robot, ee.transforms(), np.asarray(item.start_q), tool=_tool(item), t=t
        )
        ok, fails, warns, worst = check_test_motion(
            robot, jp.t, jp.q, item.safety_factor
        )
        meta.update(
            status="ok" if ok else "check-failed",
            failures=fails,
            warnings=warns,
            worst_speed_ratio=worst,
            span=list(span),
            n=int(t.shape[0]),
            duration=float(t[-1] - t[0]),
        )
        arrays = {"t": jp.t, "q": jp.q, "pose": pose}
    except SloshlabError as err:
        meta.update(status="plan-failed", failures=[str(err)])
    store.save("plan", key, meta, arrays)
    return {**meta, "key": key}


# ----------------------------------------------------------------------------- execute
