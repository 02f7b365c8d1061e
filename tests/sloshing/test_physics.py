"""Physical limits of the integrated models (none compares the code with itself)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sloshlab.sloshing import Container, bessel_roots, motion_from_arrays, predict

DT = 0.002


def _smooth_step(t: np.ndarray, t0: float, t1: float) -> tuple[np.ndarray, ...]:
    """C2 quintic ramp 0 -> 1 on [t0, t1] with derivatives."""
    T = t1 - t0
    s = np.clip((t - t0) / T, 0.0, 1.0)
    f = 10 * s**3 - 15 * s**4 + 6 * s**5
    fd = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    fdd = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return f, fd, fdd


def test_quasi_static_wall_height_tends_to_R_a_over_g() -> None:
    # slow ramp to a steady acceleration a: the free surface becomes the tilted plane
    # z = -a x / g, whose wall height is R |a| / g (reference §5)
    t = np.arange(0.0, 12.0, DT)
    f, _, _ = _smooth_step(t, 0.0, 6.0)
    a = 1.2
    acc = np.zeros((t.size, 3))
    acc[:, 0] = a * f
    acc[:, 1] = -0.5 * a * f
    c = Container(n_modes=40, zeta=0.05)
    motion = motion_from_arrays(t, acc)
    target = c.radius * math.hypot(a, 0.5 * a) / c.g
    errs = []
    for n in (1, 3, 10, 40):
        res = predict(motion, c, "multimode", n_modes=n)
        errs.append(abs(res.eta[-1] - target) / target)
    # error shrinks with the number of modes as the Dini series of r converges
    assert errs == sorted(errs, reverse=True)
    assert errs[-1] < 0.01
    # mode 1 alone carries 2/(xi^2 - 1) = 0.837 of it (independent: Bessel roots)
    xi = bessel_roots(1)[0]
    assert errs[0] == pytest.approx(1 - 2 / (xi**2 - 1), abs=2e-3)


@pytest.mark.parametrize("model", ["Ptilt", "multimode"])
def test_quasi_static_tilt_gives_R_tan_psi(model: str) -> None:
    # a slowly tilted container keeps a horizontal surface: eta = R tan(psi) in the
    # container frame
    t = np.arange(0.0, 12.0, DT)
    psi0 = math.radians(25.0)
    f, fd, fdd = _smooth_step(t, 0.0, 6.0)
    motion = motion_from_arrays(
        t,
        np.zeros((t.size, 3)),
        tilt=psi0 * f,
        tilt_rate=psi0 * fd,
        tilt_acc=psi0 * fdd,
    )
    c = Container(n_modes=40, zeta=0.05)
    res = (
        predict(motion, c, model, n_modes=40)
        if model == "multimode"
        else predict(motion, c, model)
    )
    assert res.eta[-1] == pytest.approx(c.radius * math.tan(psi0), rel=0.01)


@pytest.mark.parametrize(
    ("nl", "lin"),
    [
        ("NL2", "L2"),
        ("NLtilt", "Ltilt"),
        ("PNL", "PL"),
        ("P2", None),
        ("Ptilt", None),
        ("NLk", "Lk"),
    ],
)
def test_small_amplitude_nonlinear_tends_to_linear(nl: str, lin: str | None) -> None:
    t = np.arange(0.0, 4.0, DT)
    f, fd, fdd = _smooth_step(t, 0.5, 1.5)
    eps = 1e-3
    acc = np.zeros((t.size, 3))
    acc[:, 0] = eps * fdd * 0.3
    acc[:, 1] = -eps * fdd * 0.2
    acc[:, 2] = eps * fdd * 0.1
    motion = motion_from_arrays(
        t,
        acc,
        yaw=eps * f,
        yaw_rate=eps * fd,
        yaw_acc=eps * fdd,
        tilt=eps * f,
        tilt_rate=eps * fd,
        tilt_acc=eps * fdd,
    )
    c = Container()
    r_nl = predict(motion, c, nl)
    r_l = predict(motion, c, lin) if lin else predict(motion, c, nl, linear=True)
    scale = np.abs(r_l.states[:, :2]).max()
    assert scale > 0
    # differences are second order in the amplitude: relative size ~ eps
    np.testing.assert_allclose(
        r_nl.states[:, :2], r_l.states[:, :2], rtol=0, atol=1e-3 * scale
    )


@pytest.mark.parametrize("model", ["L2", "NL2", "PL", "PYX", "multimode", "Ltilt"])
def test_free_decay_rate_is_zeta_omega(model: str) -> None:
    c = Container(zeta=0.02)
    t = np.arange(0.0, 6.0, DT)
    motion = motion_from_arrays(t, np.zeros((t.size, 3)))
    n = {"L2": 6, "NL2": 6, "PL": 2, "PYX": 6, "multimode": 12, "Ltilt": 4}[model]
    x0 = np.zeros(n)
    x0[0] = 0.004 if model in ("L2", "NL2", "multimode", "Ltilt") else 0.1
    res = predict(
        motion, c, model, x0=x0, **({"n_modes": 3} if model == "multimode" else {})
    )
    sig = res.states[:, 0]
    # local maxima of the free oscillation
    k = np.flatnonzero((sig[1:-1] > sig[:-2]) & (sig[1:-1] >= sig[2:])) + 1
    slope = np.polyfit(t[k], np.log(sig[k]), 1)[0]
    m = c.mode(1)
    assert -slope == pytest.approx(m.zeta * m.omega, rel=0.02)
    period = np.diff(t[k]).mean()
    assert 2 * math.pi / period == pytest.approx(
        m.omega * math.sqrt(1 - m.zeta**2), rel=0.01
    )


def test_mode1_identity_multimode_vs_smd_gamma_nl() -> None:
    # linear theory mode 1 == linear SMD with the gamma_NL height (reference §5)
    t = np.arange(0.0, 5.0, DT)
    f, fd, fdd = _smooth_step(t, 0.2, 1.4)
    acc = np.column_stack([0.5 * fdd, -0.3 * fdd, 0.2 * fdd])
    motion = motion_from_arrays(t, acc)
    c = Container()
    mm = predict(motion, c, "multimode", n_modes=1)
    smd = predict(motion, c, "L2", height="gamma_nl")
    np.testing.assert_allclose(mm.eta, smd.eta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(mm.direction[50:], smd.direction[50:], atol=1e-9)


def test_harmonic_steady_state_matches_modal_formula() -> None:
    # x = X cos(W t): per mode a_n = gamma_n W^2 X / (w_n^2 - W^2 + 2 i zeta w_n W)
    X, Wf = 0.01, 12.0
    t = np.arange(0.0, 14.0, DT)
    # acceleration of x = e(t) X cos(W t), exact, with a C2 ramp e over 2 s
    T = 2.0
    s = np.clip(t / T, 0, 1)
    e = 10 * s**3 - 15 * s**4 + 6 * s**5
    ed = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    edd = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    acc_x = X * (
        edd * np.cos(Wf * t) - 2 * ed * Wf * np.sin(Wf * t) - e * Wf**2 * np.cos(Wf * t)
    )
    acc = np.column_stack([acc_x, np.zeros_like(t), np.zeros_like(t)])
    c = Container(n_modes=6, zeta=0.05)
    res = predict(motion_from_arrays(t, acc), c, "multimode", n_modes=6)
    amp = 0j
    for m in c.modes:
        amp += (
            m.gamma_nl * Wf**2 * X / (m.omega**2 - Wf**2 + 2j * m.zeta * m.omega * Wf)
        )
    steady = res.eta[t > 10.0].max()
    assert steady == pytest.approx(abs(amp), rel=2e-3)


def test_p1_between_no_yaw_and_full_yaw() -> None:
    # viscous lag: k -> 0 gives the non-rotating liquid (PYX), the lab's k = 0.1
    # (tau ~ 7 ms) gives nearly P2
    t = np.arange(0.0, 5.0, DT)
    f, fd, fdd = _smooth_step(t, 0.2, 2.2)
    th = 2 * math.pi * f
    x = 0.2 * np.sin(th)
    y = 0.2 * np.cos(th) - 0.2
    acc = np.column_stack(
        [
            np.gradient(np.gradient(x, DT), DT),
            np.gradient(np.gradient(y, DT), DT),
            np.zeros_like(t),
        ]
    )
    motion = motion_from_arrays(
        t, acc, yaw=th, yaw_rate=2 * math.pi * fd, yaw_acc=2 * math.pi * fdd
    )
    c_slow = Container(drag=Container().drag_viscous)
    p1_slow = predict(motion, c_slow, "P1")
    pyx = predict(motion, c_slow, "PYX")
    assert p1_slow.peak == pytest.approx(pyx.peak, rel=1e-3)
    p1 = predict(motion, Container(), "P1")
    p2 = predict(motion, Container(), "P2")
    assert p1.peak == pytest.approx(p2.peak, rel=0.02)
    # the wall height is frame independent: PYX and P2 see the same translation
    assert p2.peak == pytest.approx(pyx.peak, rel=0.02)


def test_parabola_term_is_forced_vortex_rise() -> None:
    t = np.arange(0.0, 3.0, DT)
    rate = 3.0
    motion = motion_from_arrays(
        t, np.zeros((t.size, 3)), yaw=rate * t, yaw_rate=np.full(t.size, rate)
    )
    res = predict(motion, Container(), "L1")
    np.testing.assert_allclose(res.eta, 0.049**2 * rate**2 / (4 * 9.80665), rtol=1e-12)
    np.testing.assert_allclose(res.extra["eta_translation"], 0.0, atol=1e-15)


@pytest.mark.parametrize("model", ["Ltilt", "NLtilt", "Ptilt", "multimode"])
def test_tilt_compensation_cancels_sloshing_end_to_end(model: str) -> None:
    # thesis eq. 2.30 / S7: tilting the container axis along -g_apparent = (0, a, g)
    # keeps the surface at rest relative to the container; tilting the other way doubles
    # it. Built from sampled TCP poses, so the adapter's signs are checked too.
    from sloshlab.frames import rot_x, transform_from
    from sloshlab.sloshing import motion_from_ee

    t = np.arange(0.0, 10.0, DT)
    f, _, _ = _smooth_step(t, 0.0, 5.0)
    a = 2.0 * f
    y = np.cumsum(np.cumsum(a) * DT) * DT
    pos = np.column_stack([np.zeros_like(t), y, np.zeros_like(t)])
    c = Container(n_modes=20)
    opts = {"n_modes": 20} if model == "multimode" else {}
    ref = c.radius * 2.0 / c.g  # R tan(atan(a/g)) for the upright container
    for sign, expected in ((1.0, 0.0), (-1.0, 2.0)):
        psi = -sign * np.arctan(a / c.g)  # R_x(psi) z = (0, -sin psi, cos psi)
        motion = motion_from_ee(t, transform_from(rot_x(psi), pos))
        eta_end = predict(motion, c, model, **opts).eta[-1]
        if expected == 0.0:
            assert eta_end < 0.01 * ref
        else:
            # single-mode NL SMD carries only 2/(xi^2-1) of the rigid-tilt part
            assert eta_end == pytest.approx(
                2.0 * ref, rel=0.2 if model == "NLtilt" else 0.05
            )
