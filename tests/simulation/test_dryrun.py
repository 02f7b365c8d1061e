"""``simulation.dryrun.dry_run``: the library side of ``sloshlab simulate-robot``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sloshlab.errors import ConfigError
from sloshlab.robots import get_robot


def _wrist_turn(n: int = 150) -> tuple[np.ndarray, np.ndarray]:
    """A 0.3 s rest-to-rest turn of joint 6 by 0.2 rad from the thesis start pose."""
    robot = get_robot("smartsix")
    t = np.arange(n) * 0.002
    q = np.tile(robot.start_configurations["lemniscate"], (n, 1))
    q[:, 5] += 0.1 * (1 - np.cos(np.pi * t / t[-1]))
    return t, q


@pytest.mark.sim
def test_kinematic_run_follows_exactly_and_writes_outputs(tmp_path: Path) -> None:
    from sloshlab.simulation.dryrun import dry_run

    t, q = _wrist_turn()
    res = dry_run(
        "smartsix",
        t,
        q,
        mode="kinematic",
        max_error=0.0,
        mcap=tmp_path / "run.mcap",
        html=tmp_path / "view.html",
    )
    # Kinematic playback sets the joints to the command: no tracking error at all, so
    # even a zero bound holds; a slow wrist turn is inside every limit.
    assert res.run.tracking.max_joint_error == 0.0
    assert not res.error_exceeded and not res.failed
    assert res.check.ok
    assert set(res.written) == {"mcap", "html"} and res.video_frames == 0
    assert all(p.stat().st_size > 0 for p in res.written.values())


@pytest.mark.sim
def test_actuated_run_is_judged_against_the_bound() -> None:
    from sloshlab.simulation.dryrun import dry_run

    t, q = _wrist_turn()
    loose = dry_run("smartsix", t, q, max_error=math.radians(5.0))
    err = loose.run.tracking.max_joint_error
    # Servos lag the command a little: a positive error, far below 5 deg.
    assert 0.0 < err < math.radians(5.0)
    assert not loose.failed and loose.written == {}
    tight = dry_run("smartsix", t, q, max_error=err / 2)
    assert tight.error_exceeded and tight.failed


@pytest.mark.parametrize("bad", [-1e-3, math.nan, math.inf])
def test_bad_bound_is_refused_before_simulating(bad: float) -> None:
    from sloshlab.simulation.dryrun import dry_run

    t, q = _wrist_turn(10)
    with pytest.raises(ConfigError, match="max_error"):
        dry_run("smartsix", t, q, max_error=bad)
