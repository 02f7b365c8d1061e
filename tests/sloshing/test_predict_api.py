"""predict(): options, integrators and the error paths."""

from __future__ import annotations

import numpy as np
import pytest

from sloshlab.errors import ConfigError, LimitError, SimulationError
from sloshlab.sloshing import MODEL_NAMES, Container, motion_from_arrays, predict

DT = 0.002


def _motion(scale: float = 1.0, dt: float = DT, duration: float = 3.0):
    t = np.arange(0.0, duration, dt)
    s = np.clip(t / 1.5, 0, 1)
    fdd = (60 * s - 180 * s**2 + 120 * s**3) / 1.5**2
    fd = (30 * s**2 - 60 * s**3 + 30 * s**4) / 1.5
    f = 10 * s**3 - 15 * s**4 + 6 * s**5
    acc = scale * np.column_stack([0.4 * fdd, -0.3 * fdd, 0.1 * fdd])
    return motion_from_arrays(
        t,
        acc,
        yaw=f,
        yaw_rate=fd,
        yaw_acc=fdd,
        tilt=0.3 * f,
        tilt_rate=0.3 * fd,
        tilt_acc=0.3 * fdd,
    )


def test_thesis_model_names_present() -> None:
    for name in (
        "P1",
        "P2",
        "L1",
        "L2",
        "NL1",
        "NL2",
        "Ltilt",
        "NLtilt",
        "Ptilt",
        "multimode",
    ):
        assert name in MODEL_NAMES


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_every_model_runs_and_is_finite(model: str) -> None:
    # PZY is singular at rest (thesis §2.1.1): fixed steps cannot follow its phi
    # alignment, so it runs with the adaptive integrator
    opts = {"method": "adaptive", "rtol": 1e-6, "atol": 1e-9} if model == "PZY" else {}
    res = predict(_motion(), Container(), model, **opts)
    assert res.model == model
    assert res.eta.shape == res.t.shape == res.direction.shape
    assert np.isfinite(res.eta).all() and (res.eta >= 0).all()
    assert res.states.shape == (res.t.size, len(res.state_names))
    assert res.peak > 1e-4


@pytest.mark.parametrize("model", ["NL1", "P2", "NLtilt", "Ptilt", "multimode"])
def test_rk4_agrees_with_adaptive_solve_ivp(model: str) -> None:
    m = _motion()
    c = Container()
    fixed = predict(m, c, model)
    adaptive = predict(m, c, model, method="adaptive", rtol=1e-10, atol=1e-13)
    # RK4 at 2 ms on a 19 rad/s mode: global error ~ (w dt)^4 ~ 1e-6 of the peak
    np.testing.assert_allclose(fixed.eta, adaptive.eta, rtol=0, atol=1e-5 * fixed.peak)


def test_extend_appends_rest_and_keeps_time() -> None:
    m = _motion()
    res = predict(m, Container(), "L2", extend=2.0)
    np.testing.assert_allclose(res.t[: m.n_steps], m.t)
    assert res.t[-1] == pytest.approx(m.t[-1] + 2.0)


def test_unknown_model_and_keyword() -> None:
    with pytest.raises(ConfigError, match="unknown sloshing model"):
        predict(_motion(), Container(), "NL3")
    with pytest.raises(TypeError, match="unexpected keyword"):
        predict(_motion(), Container(), "NL2", tolerance=1e-3)
    with pytest.raises(ConfigError, match="height"):
        predict(_motion(), Container(), "NL2", height="tan")
    with pytest.raises(ConfigError, match="motion must be a ContainerMotion"):
        predict(np.zeros((10, 3)), Container(), "NL2")  # type: ignore[arg-type]


def test_too_coarse_sampling_is_refused() -> None:
    m = _motion(dt=0.05)
    with pytest.raises(LimitError, match="sampling too coarse"):
        predict(m, Container(), "NL2")
    # the adaptive integrator does not have the restriction
    assert predict(m, Container(), "L2", method="adaptive").success


def test_divergence_is_reported_not_nan() -> None:
    m = _motion(scale=400.0)  # ~100 g: the pendulum flips over
    with pytest.raises(SimulationError, match="diverged at sample"):
        predict(m, Container(), "P2")
    res = predict(m, Container(), "P2", ignore_errors=True)
    assert not res.success and "diverged" in res.message
    assert np.isnan(res.eta[-1])


def test_spherical_parametrisations_agree() -> None:
    # ZY (thesis eq. 2.7-2.8) and YX (eq. 2.10-2.11) describe the same pendulum
    m = _motion()
    zy = predict(m, Container(), "PZY", method="adaptive", rtol=1e-9, atol=1e-12)
    yx = predict(m, Container(), "PYX")
    assert zy.peak == pytest.approx(yx.peak, rel=1e-3)
    k = yx.eta > 0.2 * yx.peak
    np.testing.assert_allclose(zy.eta[k], yx.eta[k], rtol=5e-3)


def test_compiled_input_staging_matches_model_inputs() -> None:
    from sloshlab.sloshing.integrate import fill_inputs

    m = _motion()
    m = type(m)(
        **{
            **{f: getattr(m, f) for f in m.__dataclass_fields__},
            "tilt_axis": np.array([0.6, 0.8, 0.0]),
        }
    )
    out = np.empty((m.n_steps, m.model_inputs().shape[1]))
    fill_inputs(m, out)
    np.testing.assert_allclose(out, m.model_inputs(), rtol=0, atol=1e-15)


def test_rk4_drivers_share_one_broadcast_rule() -> None:
    # the serial driver (B < 8) and the parallel one (B >= 8) index shared (1-row) and
    # per-member operands alike: member k of a batch of 9 equals member k of a batch of 3
    from sloshlab.errors import ShapeError
    from sloshlab.sloshing._specs import _SPECS, _params
    from sloshlab.sloshing.integrate import MODEL_IDS, rk4_batch

    t = np.arange(0.0, 1.0, 0.002)
    acc = np.zeros((t.size, 3))
    acc[:, 0] = np.sin(2 * np.pi * t)
    U = motion_from_arrays(t, acc).model_inputs()[None]
    spec = _SPECS["NL2"]
    P = np.stack(
        [_params(spec, Container(radius=0.04 + 0.002 * k))[0] for k in range(9)]
    )
    mid = MODEL_IDS[spec.rhs]
    big, _ = rk4_batch(mid, 0.0, 0.002, U, np.zeros((9, 6)), P, n_check=2, limit=1.0)
    small, _ = rk4_batch(
        mid, 0.0, 0.002, U, np.zeros((3, 6)), P[:3], n_check=2, limit=1.0
    )
    np.testing.assert_array_equal(big[:3], small)
    assert np.abs(big[0] - big[8]).max() > 0  # the members differ: P is per member
    with pytest.raises(ShapeError, match="P has 2 rows"):
        rk4_batch(mid, 0.0, 0.002, U, np.zeros((3, 6)), P[:2], n_check=2, limit=1.0)
