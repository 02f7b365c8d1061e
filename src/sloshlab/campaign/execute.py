"""The execute stage of a campaign motion: stream it to the backend, record it.

A generated joint move to the start configuration, the test motion, a rest of
``settle_s`` and the return move, all streamed by
:class:`~sloshlab.execution.streamer.Streamer` to the backend's driver interface
(MuJoCo on simulated time for ``sim``, the driver topics on the wall clock for
``ros1``/``dds``); records the commanded and the achieved joints and writes the MCAP
log of the test motion (see :mod:`sloshlab.campaign.stages`).
"""

import abc
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab.campaign.plan import (
    MOVE_SAFETY_FACTOR,
    PRE_REST,
    STREAM_DT,
    WorkItem,
    _tool,
)
from sloshlab.campaign.store import Store, stage_key
from sloshlab.errors import SloshlabError

__all__ = ["active_streamer", "execute_item", "executed_key"]

#: The streamer now driving the arm (for a stop signal to bring it to rest).
_ACTIVE: list[Any] = []


def active_streamer() -> Any:
    """Return the :class:`~sloshlab.execution.streamer.Streamer` streaming now, or None."""
    return _ACTIVE[-1] if _ACTIVE else None


class _Executor(abc.ABC):
    """The driver interface a campaign streams to (one robot, one clock)."""

    timebase: Any
    sink: Any
    source: Any

    @abc.abstractmethod
    def q_now(self) -> NDArray[np.float64]:
        """Return the measured joints now [rad]."""

    @abc.abstractmethod
    def hold(self, duration: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Hold the last command for ``duration`` [s]; return the measured ``(t, q)``."""

    @abc.abstractmethod
    def close(self) -> None:
        """Release the robot's endpoints."""

    def health(self) -> str | None:
        return None


class _SimExecutor(_Executor):
    def __init__(self, item: WorkItem, robot: Any) -> None:
        from sloshlab.campaign.simrobot import SimulatedArm

        self.arm = SimulatedArm(robot, robot.home, tool=_tool(item))
        self.timebase = self.arm.timebase
        self.sink = self.source = self.arm

    def q_now(self) -> NDArray[np.float64]:
        return self.arm.q

    def hold(self, duration: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.arm.hold(duration)

    def close(self) -> None:
        self.arm.close()


class _TopicExecutor(_Executor):
    """The driver topics of the real arm (or of ``sloshlab driver``) on the wall clock."""

    def __init__(
        self, item: WorkItem, robot: Any, connect_timeout: float = 10.0
    ) -> None:
        from sloshlab.execution.core import DRIVER_COMMAND_TOPIC, DRIVER_STATE_TOPIC
        from sloshlab.execution.streamer import WallTimebase

        self._closers: list[Any] = []
        self._monitor: Any = None
        if item.backend == "ros1":
            from sloshlab.execution import ros1 as tr

            tr.init_node("sloshlab_run")
            self._monitor = tr.MasterMonitor()
            self._closers.append(self._monitor)
        else:
            from sloshlab.execution import dds as tr  # type: ignore[no-redef]
        self.source = tr.JointStateSubscriber(DRIVER_STATE_TOPIC)
        self.sink = tr.JointStatePublisher(
            DRIVER_COMMAND_TOPIC, tuple(robot.joint_names)
        )
        self._closers += [self.source, self.sink]
        self.robot = robot
        self.timebase = WallTimebase()
        self.source.wait_for_state(connect_timeout)
        self.sink.wait_for_subscribers(1, connect_timeout)
        time.sleep(0.05)

    def q_now(self) -> NDArray[np.float64]:
        st = self.source.latest()
        q: NDArray[np.float64] = np.array(
            st.ordered(self.robot.joint_names), dtype=np.float64
        )
        return q

    def hold(self, duration: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = int(round(duration / STREAM_DT))
        t0 = self.timebase.now()
        t = np.empty(n)
        q = np.empty((n, 6))
        for i in range(n):
            self.timebase.sleep_until(t0 + (i + 1) * STREAM_DT)
            t[i] = self.timebase.now()
            q[i] = self.q_now()
        return t, q

    def health(self) -> str | None:
        return None if self._monitor is None else self._monitor.problem()

    def close(self) -> None:
        for c in self._closers:
            c.close()


def _stream(
    ex: _Executor,
    robot: Any,
    t: NDArray[np.float64],
    q: NDArray[np.float64],
    *,
    role: str,
    safety_factor: float,
    what: str,
    overrun: str,
    record: bool = False,
    log: Any = None,
) -> tuple[Any, NDArray[np.float64], NDArray[np.float64]]:
    """Validate ``(t, q)`` from the arm's current state and stream it (one engine)."""
    from sloshlab.errors import ExecutionError
    from sloshlab.execution.core import validate_trajectory
    from sloshlab.execution.streamer import StreamConfig, Streamer

    traj = validate_trajectory(
        robot,
        t,
        q,
        q_current=ex.q_now(),
        dt=STREAM_DT,
        role=role,
        safety_factor=safety_factor,
        source=what,
    )
    cmd: list[NDArray[np.float64]] = []
    ach: list[NDArray[np.float64]] = []

    def on_cycle(k: int, q_cmd: NDArray[np.float64], fb: Any) -> None:
        if record:
            cmd.append(q_cmd.copy())
            ach.append(
                np.array(fb.position if fb is not None else q_cmd, dtype=np.float64)
            )
        if log is not None:
            log.write_command(q_cmd, k * traj.dt)
            if fb is not None:
                log.write_state(fb)

    health = ex.health if not isinstance(ex, _SimExecutor) else None
    st = Streamer(
        traj,
        ex.sink,
        robot,
        source=ex.source,
        config=StreamConfig(overrun=overrun),
        health=health,
        on_cycle=on_cycle,
        timebase=ex.timebase,
    )
    _ACTIVE.append(st)
    try:
        res = st.run()
    finally:
        _ACTIVE.remove(st)
    if res.status == "canceled":  # a stop signal: the arm is at rest on the path
        raise KeyboardInterrupt
    if not res.ok:
        msg = f"{what}: the stream stopped ({res.status}: {res.reason})"
        raise ExecutionError(msg)
    return res, np.array(cmd).reshape(-1, 6), np.array(ach).reshape(-1, 6)


def _move_to_start(
    ex: _Executor, robot: Any, start_q: Any, item: WorkItem, what: str
) -> Any:
    """Stream a generated joint move from where the arm is to ``start_q``; return it."""
    from sloshlab.trajectory import plan_joint_move

    mv = plan_joint_move(
        robot, ex.q_now(), start_q, item.move_duration, safety_factor=MOVE_SAFETY_FACTOR
    )
    _stream(
        ex,
        robot,
        mv.t,
        mv.q,
        role="move",
        safety_factor=MOVE_SAFETY_FACTOR,
        what=f"{item.label}: {what}",
        overrun=item.overrun,
    )
    return mv


def executed_key(item: WorkItem, plan: dict[str, Any]) -> str:
    """Return the key of an item's execution (plan, backend, moves, settle)."""
    return stage_key(
        "execute",
        {
            "plan": plan["key"],
            "backend": item.backend,
            "move": item.move_duration,
            "settle": item.settle,
            "overrun": item.overrun,
            "robot": item.robot,
            "tool": item.tool_offset,
        },
    )


def execute_item(
    item: WorkItem,
    plan: dict[str, Any],
    store: Store | None = None,
    *,
    allow: bool = True,
    force: bool = False,
) -> dict[str, Any]:
    """Move to the start, run the test motion, rest, return (cached).

    ``allow=False`` returns the stored execution or a ``skipped`` record without moving
    anything (a real robot's motion already executed, see ``--rerun``); ``force=True``
    executes again even when a stored execution exists.
    """
    store = store or Store(item.out)
    key = executed_key(item, plan)
    hit = None if force else store.load("execute", key)
    if hit is not None:
        return {**hit[0], "key": key}
    if plan["status"] != "ok":
        return {"status": "skipped", "reason": f"plan: {plan['status']}", "key": key}
    if not allow:
        return {
            "status": "skipped",
            "key": key,
            "reason": "already executed on the robot (DIR/executed.json), with other "
            f"inputs or its result gone; pass --rerun {item.motion} to execute "
            "it again",
        }
    from sloshlab.robots import get_robot

    robot = get_robot(item.robot)
    stored = store.load("plan", plan["key"], count=False)
    assert stored is not None
    arr = stored[1]
    q_test = arr["q"]
    t_test = arr["t"]
    start_q = q_test[0]
    if item.backend == "none":  # plan only: the commanded motion, then the rest
        n_set = int(round(item.settle / STREAM_DT))
        n = q_test.shape[0]
        t = np.arange(n + n_set) * STREAM_DT
        q = np.concatenate([q_test, np.repeat(q_test[-1:], n_set, axis=0)])
        meta_none = {
            "motion": item.motion,
            "backend": "none",
            "status": "ok",
            "n_cycles": 0,
            "overruns": 0,
            "tracking_max_joint_rad": 0.0,
            "tracking_max_tcp_m": 0.0,
            "move_duration_s": 0.0,
            "move_stretched": False,
            "return_duration_s": 0.0,
            "log": "",
            "wall_s": 0.0,
        }
        store.save("execute", key, meta_none, {"t": t, "q_cmd": q, "q": q})
        return {**meta_none, "key": key}
    from sloshlab.simulation.simulate import tracking_error

    t_wall = time.perf_counter()
    ex: _Executor = (
        _SimExecutor(item, robot)
        if item.backend == "sim"
        else _TopicExecutor(item, robot)
    )
    log_path = Path(item.out) / "logs" / f"{item.label}.mcap"
    meta: dict[str, Any] = {"motion": item.motion, "backend": item.backend}
    try:
        mv = _move_to_start(ex, robot, start_q, item, "move to the start")
        ex.hold(PRE_REST)
        from sloshlab.execution.log import ExperimentLog

        tmp_log = log_path.with_name(f".{log_path.name}.tmp")
        with ExperimentLog(tmp_log, joint_names=robot.joint_names) as log:
            res, q_cmd, q_ach = _stream(
                ex,
                robot,
                t_test,
                q_test,
                role="test",
                safety_factor=item.safety_factor,
                what=f"{item.label}: test motion",
                record=True,
                log=log,
                overrun=item.overrun,
            )
            log.write_stats(res, None, STREAM_DT)
        tmp_log.replace(log_path)
        t_set, q_set = ex.hold(item.settle)
        rv = _move_to_start(ex, robot, start_q, item, "return to the start")
    except KeyboardInterrupt:
        ex.close()
        raise
    except SloshlabError as err:
        meta.update(status="execute-failed", reason=str(err))
        ex.close()
        if item.backend == "sim":  # deterministic: the failure is a result
            store.save("execute", key, meta)
        return {**meta, "key": key}
    ex.close()
    n = q_cmd.shape[0]
    t = np.concatenate(
        [
            np.arange(n) * STREAM_DT,
            n * STREAM_DT + np.arange(t_set.shape[0]) * STREAM_DT,
        ]
    )
    q_a = np.concatenate([q_ach, q_set])
    q_c = np.concatenate([q_cmd, np.repeat(q_cmd[-1:], t_set.shape[0], axis=0)])
    tr = tracking_error(robot, q_cmd, q_ach, tool=_tool(item))
    meta.update(
        status="ok",
        n_cycles=int(res.n_sent),
        lateness_p99_s=res.stats.get("p99", 0.0),
        overruns=int(res.stats.get("overruns", 0)),
        tracking_max_joint_rad=float(tr.max_joint_error),
        tracking_max_tcp_m=float(tr.max_position_error),
        move_duration_s=float(mv.duration),
        move_stretched=bool(mv.stretched),
        return_duration_s=float(rv.duration),
        log=str(log_path.relative_to(item.out)),
        wall_s=time.perf_counter() - t_wall,
    )
    store.save("execute", key, meta, {"t": t, "q_cmd": q_c, "q": q_a})
    return {**meta, "key": key}


# ----------------------------------------------------------------------------- analyse
