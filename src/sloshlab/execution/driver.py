"""A simulated C4G driver: the thesis Driver's duties without the proprietary link.

The real driver (thesis §3.2.3) takes a configuration on
``/comau_smart_six/joint_command`` and moves the arm there "as fast as possible"; it
manages alarms, filters step changes, and blocks and switches the robot off when a
500 Hz deadline is missed. :class:`SimulatedDriver` reproduces those duties on a
kinematic arm, one :meth:`step` per 2 ms cycle:

* **limit alarms** -- a command outside the joint limits, or one that would need more
  than ``v_max`` from the current position, raises an alarm; the driver latches a
  fault and brakes to rest (commands are then ignored until :meth:`reset`);
* **step filtering** -- the arm follows the command through a rate limiter bounded by
  ``v_max`` and ``a_max`` (a smooth stream is tracked exactly; a step becomes a ramp);
* **deadline monitoring** -- while the arm moves, a gap between commands longer than
  ``deadline`` raises a "deadline missed" alarm and the arm brakes to rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.robots.model import RobotModel

__all__ = ["DriverConfig", "SimulatedDriver"]


@dataclass(frozen=True, slots=True)
class DriverConfig:
    """Settings of :class:`SimulatedDriver` (SI units).

    Attributes
    ----------
    dt : float
        Cycle time [s] (0.002).
    deadline : float
        Longest allowed gap between commands while moving [s]. The RTAI driver uses one
        cycle; the default 50 ms suits a non-real-time publisher.
    max_command_speed : float
        A command further than ``max_command_speed * v_max * gap`` from the last one is
        a jump alarm (default 1.0: faster than the joint can go).
    acceleration : array-like or None
        Acceleration bound of the step filter [rad/s^2] (default: the robot's limits,
        else ``v_max / 0.2 s``).
    freeze_after : float or None
        Fault injection: after this many seconds of commands the arm stops where it is
        and ignores commands, without an alarm (a seized axis) [s].
    lag : float
        Fault injection: the arm follows each command this much later [s] (a sluggish
        servo); 0 = none.
    die_after : float or None
        Fault injection: after this many seconds of commands the driver stops
        publishing joint states (a crashed driver; :attr:`SimulatedDriver.dead`) [s].
    """

    dt: float = 0.002
    deadline: float = 0.05
    max_command_speed: float = 1.0
    acceleration: npt.ArrayLike | None = None
    freeze_after: float | None = None
    lag: float = 0.0
    die_after: float | None = None

    def __post_init__(self) -> None:
        for name in ("dt", "deadline", "max_command_speed"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                msg = f"driver {name} must be > 0, got {v!r}"
                raise ConfigError(msg)
        for name in ("freeze_after", "die_after"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0):
                msg = f"driver {name} must be >= 0 s or None, got {v!r}"
                raise ConfigError(msg)
        if not (math.isfinite(self.lag) and self.lag >= 0):
            msg = f"driver lag must be >= 0 s, got {self.lag!r}"
            raise ConfigError(msg)


@dataclass(slots=True)
class _Alarm:
    time: float
    text: str


@dataclass(slots=True)
class SimulatedDriver:
    """Kinematic Smart SiX behind a driver (see the module docstring).

    Parameters
    ----------
    robot : RobotModel
    q0 : array-like, shape (6,)
        Initial configuration [rad].
    config : DriverConfig, optional
    """

    robot: RobotModel
    q0: npt.ArrayLike
    config: DriverConfig = field(default_factory=DriverConfig)
    q: NDArray[np.float64] = field(init=False)
    v: NDArray[np.float64] = field(init=False)
    target: NDArray[np.float64] = field(init=False)
    target_velocity: NDArray[np.float64] = field(init=False)
    time: float = field(init=False, default=0.0)
    fault: str = field(init=False, default="")
    alarms: list[_Alarm] = field(init=False, default_factory=list)
    n_commands: int = field(init=False, default=0)
    stop_reason: str = field(
        init=False, default=""
    )  # why the node stopped (SIGTERM, ...)
    _last_cmd_time: float | None = field(init=False, default=None)
    _first_cmd_time: float | None = field(init=False, default=None)
    _delayed: list[tuple[float, NDArray[np.float64]]] = field(
        init=False, default_factory=list
    )
    _acc: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        q0 = np.asarray(self.q0, dtype=np.float64)
        if q0.shape != (6,) or not np.isfinite(q0).all():
            msg = f"initial configuration must be 6 finite angles, got {self.q0!r}"
            raise ConfigError(msg)
        if not self.robot.within_limits(q0):
            msg = f"initial configuration {np.degrees(q0).round(2).tolist()} deg is outside the joint limits"
            raise ConfigError(msg)
        self.q = q0.copy()
        self.v = np.zeros(6)
        self.target = q0.copy()
        self.target_velocity = np.zeros(6)
        acc = self.config.acceleration
        if acc is None:
            acc = self.robot.acceleration_limits
        if acc is None:
            acc = self.robot.velocity_limits / 0.2
        self._acc = np.broadcast_to(np.asarray(acc, dtype=np.float64), (6,)).copy()

    # -------------------------------------------------------------- commands
    def _alarm(self, text: str) -> None:
        self.alarms.append(_Alarm(self.time, text))
        if not self.fault:
            self.fault = text
        self.target = self.q.copy()  # brake to rest where we are
        self.target_velocity = np.zeros(6)

    def _since_first(self) -> float:
        return (
            -1.0 if self._first_cmd_time is None else self.time - self._first_cmd_time
        )

    @property
    def frozen(self) -> bool:
        """True once the injected freeze (``config.freeze_after``) has started."""
        fa = self.config.freeze_after
        return fa is not None and self._since_first() >= fa

    @property
    def dead(self) -> bool:
        """True once the injected crash (``config.die_after``) has started: no states."""
        da = self.config.die_after
        return da is not None and self._since_first() >= da

    def command(self, q_cmd: npt.ArrayLike) -> bool:
        """Accept one commanded configuration [rad]; return False if it was refused."""
        q = np.asarray(q_cmd, dtype=np.float64)
        if self.fault:
            return False
        if self._first_cmd_time is None:
            self._first_cmd_time = self.time
        if self.frozen:
            return False
        if self.config.lag > 0:
            self._delayed.append((self.time + self.config.lag, q.copy()))
            return True
        return self._accept(q, q_cmd)

    def _accept(self, q: NDArray[np.float64], q_cmd: npt.ArrayLike) -> bool:
        if q.shape != (6,) or not np.isfinite(q).all():
            self._alarm(f"malformed command {q_cmd!r}: expected 6 finite joint values")
            return False
        lo, hi = self.robot.joint_limits[:, 0], self.robot.joint_limits[:, 1]
        bad = np.flatnonzero((q < lo) | (q > hi))
        if bad.size:
            j = int(bad[0])
            self._alarm(
                f"limit alarm: joint {j + 1} command {np.degrees(q[j]):.2f} deg outside "
                f"[{np.degrees(lo[j]):.0f}, {np.degrees(hi[j]):.0f}] deg"
            )
            return False
        gap = (
            self.config.dt
            if self._last_cmd_time is None
            else max(self.config.dt, self.time - self._last_cmd_time)
        )
        ref = self.target if self._last_cmd_time is not None else self.q
        speed = np.abs(q - ref) / gap
        allowed = self.config.max_command_speed * self.robot.velocity_limits
        over = np.flatnonzero(speed > allowed)
        if over.size:
            j = int(over[np.argmax(speed[over] / allowed[over])])
            self._alarm(
                f"step alarm: joint {j + 1} command jumps {np.degrees(abs(q[j] - ref[j])):.3f} deg "
                f"in {gap * 1e3:.1f} ms ({speed[j]:.2f} rad/s > {allowed[j]:.2f} rad/s)"
            )
            return False
        self.target_velocity = (
            (q - ref) / gap if self._last_cmd_time is not None else np.zeros(6)
        )
        self.target = q.copy()
        self._last_cmd_time = self.time
        self.n_commands += 1
        return True

    def reset(self) -> None:
        """Clear a latched fault (only once the arm is at rest)."""
        if np.abs(self.v).max() > 0.0:
            return
        self.fault = ""
        self.target = self.q.copy()
        self._last_cmd_time = None

    @property
    def moving(self) -> bool:
        """True while the arm or the command stream moves faster than ``a_max * dt``.

        That speed is what the arm can shed in one cycle: below it a stream that ends is
        a normal end of motion, above it the stream stopped mid-motion.
        """
        thr = self._acc * self.config.dt
        return bool(
            (np.abs(self.v) > thr).any() or (np.abs(self.target_velocity) > thr).any()
        )

    # -------------------------------------------------------------- cycle
    def step(self) -> NDArray[np.float64]:
        """Advance one cycle; return the new joint positions [rad]."""
        dt = self.config.dt
        self.time += dt
        if self.frozen:
            self.v = np.zeros(6)
            self.target = self.q.copy()
            self.target_velocity = np.zeros(6)
            return self.q.copy()
        if self.fault:  # a latched fault: commands still in the lag line are void
            self._delayed.clear()
        while self._delayed and self._delayed[0][0] <= self.time + 1e-12:
            _, qd = self._delayed.pop(0)
            self._accept(qd, qd)
        if (
            not self.fault
            and self._last_cmd_time is not None
            and self.moving
            and self.time - self._last_cmd_time > self.config.deadline + 1e-12
        ):
            self._alarm(
                f"deadline missed: no command for {(self.time - self._last_cmd_time) * 1e3:.1f} ms "
                f"while moving (deadline {self.config.deadline * 1e3:.1f} ms); robot stopped"
            )
        if self.fault:
            return self._brake_impl(dt)
        err = self.target - self.q
        vmax = self.robot.velocity_limits
        # feed-forward of the command stream's own speed while it is still ahead, plus a
        # correction no faster than the speed from which the error can be closed under
        # a_max; never asking for more than the remaining error in one cycle
        # (discrete braking: v dt + v^2 / 2a <= |err|)
        ad = self._acc * dt
        v_brake = np.sqrt(ad * ad + 2.0 * self._acc * np.abs(err)) - ad
        v_fb = np.sign(err) * np.minimum(np.abs(err) / dt, v_brake)
        v_ff = np.where(self.target_velocity * err > 0, self.target_velocity, 0.0)
        v_des = np.clip(v_ff + v_fb, -vmax, vmax)
        # towards the target, no faster than the arm can stop within the error plus the
        # target's own stopping distance at a_max (v_ff^2 / 2a): v_fb alone assumes a
        # target at rest, so a lagging arm catching up at v_ff + v_fb overshot the end
        # of the motion by ~v_ff v_fb / a (issue 14: 9.4 mrad). Tracking is unchanged:
        # with err = v_ff dt the bound is sqrt((ad + v_ff)^2) - ad = v_ff.
        v_stop = np.sqrt(ad * ad + 2.0 * self._acc * np.abs(err) + v_ff * v_ff) - ad
        v_des = np.where(
            v_des * err > 0, np.sign(v_des) * np.minimum(np.abs(v_des), v_stop), v_des
        )
        v_des = np.where(np.abs(v_des * dt) > np.abs(err), err / dt, v_des)
        # the arm's acceleration is bounded: a command that stops abruptly is overshot
        v_new = self.v + np.clip(v_des - self.v, -self._acc * dt, self._acc * dt)
        self.q = self.q + v_new * dt
        self.v = v_new
        return self.q.copy()

    def _brake_impl(self, dt: float) -> NDArray[np.float64]:
        # decelerate each joint at its bound until at rest
        dv = np.clip(-self.v, -self._acc * dt, self._acc * dt)
        v_new = self.v + dv
        self.q = self.q + 0.5 * (self.v + v_new) * dt
        self.v = v_new
        self.q = np.clip(
            self.q, self.robot.joint_limits[:, 0], self.robot.joint_limits[:, 1]
        )
        self.target = self.q.copy()
        self.target_velocity = np.zeros(6)
        return self.q.copy()

    def brake(self) -> NDArray[np.float64]:
        """Advance one cycle braking at ``a_max`` (no alarm); return the joints [rad].

        Used when the driver node shuts down: the arm comes to rest in
        ``max(|v| / a_max)`` seconds instead of stopping dead.
        """
        self.time += self.config.dt
        return self._brake_impl(self.config.dt)

    @property
    def at_rest(self) -> bool:
        """True when no joint moves."""
        return bool(np.abs(self.v).max() == 0.0)
