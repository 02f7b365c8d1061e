"""The one joint trajectory type: construction rules, ``at(t)``, ``duration``, ``dt``."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.typing import NDArray

from sloshlab.errors import LimitError, ShapeError
from sloshlab.joint_trajectory import JointTrajectory
from sloshlab.trajectory import joint_move


def _f64(x: object) -> NDArray[np.float64]:
    return np.asarray(x, dtype=np.float64)


ANGLES = st.floats(-6.0, 6.0, allow_nan=False, allow_infinity=False)


@st.composite
def trajectories(draw: st.DrawFn, *, with_qd: bool) -> JointTrajectory:
    n = draw(st.integers(1, 12))
    steps = draw(
        arrays(np.float64, n - 1, elements=st.floats(1e-3, 2.0, allow_nan=False))
    )
    t0 = draw(st.floats(-10.0, 10.0, allow_nan=False))
    t = t0 + np.concatenate([[0.0], np.cumsum(steps)])
    q = draw(arrays(np.float64, (n, 6), elements=ANGLES))
    qd = draw(arrays(np.float64, (n, 6), elements=ANGLES)) if with_qd else None
    return JointTrajectory(t=t, q=q, qd=qd)


@settings(max_examples=60, deadline=None)
@given(st.booleans().flatmap(lambda b: trajectories(with_qd=b)))
def test_at_the_samples_gives_the_samples(jt: JointTrajectory) -> None:
    np.testing.assert_array_equal(jt.at(jt.t), jt.q)
    for k in (0, len(jt) - 1):
        np.testing.assert_array_equal(jt.at(float(jt.t[k])), jt.q[k])


def _cubic(
    c: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:  # q = c0 + c1 t + c2 t^2 + c3 t^3
    q = c[0] + c[1] * t[:, None] + c[2] * t[:, None] ** 2 + c[3] * t[:, None] ** 3
    qd = c[1] + 2 * c[2] * t[:, None] + 3 * c[3] * t[:, None] ** 2
    return q, qd


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, (4, 6), elements=st.floats(-2.0, 2.0, allow_nan=False)),
    st.integers(2, 8),
    arrays(np.float64, 7, elements=st.floats(0.0, 1.0)),
)
def test_hermite_is_exact_for_cubic_motions(
    c: np.ndarray, n: int, u: np.ndarray
) -> None:
    # a cubic polynomial sampled with its exact derivative at uneven knots
    t = np.sort(np.concatenate([[0.0, 1.0], np.linspace(0.1, 0.9, n - 2) ** 1.5]))
    q, qd = _cubic(c, t)
    jt = JointTrajectory(t=t, q=q, qd=qd)
    q_ref, _ = _cubic(c, u)
    np.testing.assert_allclose(jt.at(u), q_ref, rtol=0, atol=1e-12)


def test_without_speeds_the_interpolation_is_linear() -> None:
    t = np.array([0.0, 1.0, 3.0])
    q = np.outer([0.0, 2.0, -2.0], np.arange(1.0, 7.0))
    jt = JointTrajectory(t=t, q=q)
    np.testing.assert_allclose(jt.at(0.5), np.arange(1.0, 7.0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(jt.at(2.0), np.zeros(6), rtol=0, atol=1e-15)
    assert jt.at(np.array([0.25, 2.5])).shape == (2, 6)


def test_a_joint_move_is_reproduced_between_its_samples() -> None:
    # the quintic law sampled at 2 ms: Hermite through (q, qd) vs the law at mid-samples
    qs, qe = np.zeros(6), np.array([1.0, -0.5, 0.2, 0.0, 0.3, -1.0])
    coarse = joint_move(qs, qe, 2.0, law="quintic", dt=0.01)
    fine = joint_move(qs, qe, 2.0, law="quintic", dt=0.002)
    assert coarse.qd is not None and fine.qd is not None
    np.testing.assert_allclose(coarse.at(fine.t), fine.q, rtol=0, atol=1e-7)


def test_outside_the_span_is_an_error_or_held() -> None:
    jt = JointTrajectory(t=np.array([1.0, 2.0]), q=np.stack([np.zeros(6), np.ones(6)]))
    with pytest.raises(LimitError, match=r"time 2\.5 s is outside .*\[1\.0, 2\.0\]"):
        jt.at(2.5)
    with pytest.raises(LimitError, match="outside"):
        jt.at(np.array([1.5, 0.0]))
    np.testing.assert_array_equal(jt.at(2.5, clamp=True), np.ones(6))
    np.testing.assert_array_equal(jt.at(-3.0, clamp=True), np.zeros(6))
    np.testing.assert_array_equal(jt.at(2.0 + 1e-12), np.ones(6))
    with pytest.raises(ShapeError, match="NaN"):
        jt.at(float("nan"))


def test_duration_and_dt() -> None:
    t = _f64(0.5 + np.arange(11) * 0.002)
    jt = JointTrajectory(t=t, q=np.zeros((11, 6)))
    assert jt.duration == pytest.approx(0.02, abs=1e-15)
    assert jt.dt == pytest.approx(0.002, rel=1e-9)
    uneven = JointTrajectory(t=np.array([0.0, 1.0, 3.0]), q=np.zeros((3, 6)))
    assert uneven.dt is None and uneven.duration == 3.0
    one = JointTrajectory(t=np.array([4.0]), q=np.ones((1, 6)))
    assert one.dt is None and one.duration == 0.0 and len(one) == 1
    np.testing.assert_array_equal(one.at(4.0), np.ones(6))


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 20), st.data())
def test_construction_names_the_bad_sample(n: int, data: st.DataObject) -> None:
    k = data.draw(st.integers(1, n - 1))
    j = data.draw(st.integers(0, 5))
    t = _f64(np.arange(n) * 0.002)
    q = np.zeros((n, 6))
    back = t.copy()
    back[k] = back[k - 1] - data.draw(st.sampled_from([0.0, 0.001]))
    with pytest.raises(
        ShapeError,
        match=rf"sample {k} has t = .* strictly increase|strictly increase; sample {k} ",
    ):
        JointTrajectory(t=back, q=q)
    bad_q = q.copy()
    bad_q[k, j] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    with pytest.raises(ShapeError, match=rf"sample {k}, joint {j + 1} is"):
        JointTrajectory(t=t, q=bad_q)
    with pytest.raises(ShapeError, match=rf"joint speed at sample {k}, joint {j + 1}"):
        JointTrajectory(t=t, q=q, qd=bad_q)
    bad_t = t.copy()
    bad_t[k] = np.nan
    with pytest.raises(ShapeError, match=rf"time at sample {k} is nan"):
        JointTrajectory(t=bad_t, q=q)


def test_construction_refuses_wrong_shapes() -> None:
    t = _f64(np.arange(4) * 0.1)
    with pytest.raises(ShapeError, match=r"q of shape \(4, 6\).* got \(4, 5\)"):
        JointTrajectory(t=t, q=np.zeros((4, 5)))
    with pytest.raises(ShapeError, match=r"q of shape \(4, 6\).* got \(3, 6\)"):
        JointTrajectory(t=t, q=np.zeros((3, 6)))
    with pytest.raises(ShapeError, match=r"n_steps >= 1, got \(0,\)"):
        JointTrajectory(t=np.zeros(0), q=np.zeros((0, 6)))
    with pytest.raises(ShapeError, match=r"qdd of the shape of q \(4, 6\), got \(4,\)"):
        JointTrajectory(t=t, q=np.zeros((4, 6)), qdd=np.zeros(4))
    with pytest.raises(ShapeError, match="numeric"):
        JointTrajectory(t=t, q=[["a"] * 6] * 4)  # type: ignore[arg-type]


def test_every_layer_hands_out_the_one_type() -> None:
    from sloshlab.execution.core import validate_trajectory
    from sloshlab.robots import get_robot, solve_path
    from sloshlab.trajectory import plan_joint_move

    robot = get_robot("smartsix")
    qs = robot.start_configurations["rotdec"]
    qe = robot.start_configurations["tilting"]
    planned = plan_joint_move(robot, qs, qe, 3.0)
    assert type(planned.trajectory) is JointTrajectory
    assert planned.trajectory.qd is not None and planned.q is planned.trajectory.q
    validated = validate_trajectory(robot, planned.t, planned.q, q_current=qs)
    assert type(validated.trajectory) is JointTrajectory
    assert validated.trajectory.dt == pytest.approx(validated.dt, rel=1e-12)
    path = solve_path(robot, robot.fk(planned.q[::50]), qs, t=planned.t[::50])
    assert type(path.trajectory) is JointTrajectory
    np.testing.assert_allclose(path.q, planned.q[::50], rtol=0, atol=1e-9)
    assert path.branch.shape == path.t.shape
