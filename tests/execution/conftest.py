"""Fixtures of the execution tests: smooth joint trajectories of the Smart SiX."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.robots import get_robot

DT = 0.002


def _smooth_move(q0, dq, duration, dt=DT):
    """Cosine (rest-to-rest) move from ``q0`` by ``dq`` in ``duration`` [s]."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    s = 0.5 * (1 - np.cos(np.pi * t / t[-1]))
    return t, np.asarray(q0)[None, :] + s[:, None] * np.asarray(dq)[None, :]


@pytest.fixture(scope="session")
def smooth_move():
    """The cosine rest-to-rest move generator ``(q0, dq, duration, dt) -> (t, q)``."""
    return _smooth_move


@pytest.fixture(scope="session")
def robot():
    return get_robot("smartsix")


@pytest.fixture(scope="session")
def q_start(robot):
    return np.array(robot.start_configurations["matrix2024"], dtype=float)
