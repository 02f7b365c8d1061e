"""Issue 11: one experiment per hypothesis for the family split, on the lab's data.

Run from the repository root (needs the MATRIX extract; ~1 min on 2 cores)::

    .venv/bin/python docs/notes/experiments/issue11_hypotheses.py [DATASET]

Every line prints, per family, median / mean / max |E%| and the signed mean E% of one
model with one parameter set over the 18 measured 2024 series, nothing fitted per
motion. The numbers are copied into docs/notes/issue-11.md.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from sloshlab.analysis.families import family_table
from sloshlab.campaign.validation import PreparedPair, prepare_pairs, score_prepared
from sloshlab.errors import SloshlabError
from sloshlab.sloshing import Container

FAMILIES = ("Lemniscate", "RotDec", "TranslRotDec")


def run(
    pairs: list[PreparedPair],
    label: str,
    model: str,
    container: Container,
    options: Mapping[str, Any] | None = None,
) -> dict[str, dict[str, Any]]:
    rows, failed = [], []
    for p in pairs:
        try:
            r = score_prepared(p, container, model, predict_options=options)
        except SloshlabError as err:
            failed.append(f"{p.name}: {err}")
            continue
        rows.append(
            {
                "model": model,
                "motion": p.name,
                "family": p.family,
                "E_pct": r.scores.peak_error_pct,
            }
        )
    table = {r["family"]: r for r in family_table(rows)}
    cells = []
    for fam in (*FAMILIES, "all"):
        r = table.get(fam)
        cells.append(
            "—"
            if r is None
            else (
                f"{r['median_abs_E_pct']:5.1f}/{r['mean_abs_E_pct']:5.1f}/{r['max_abs_E_pct']:5.1f}"
                f" ({r['signed_mean_E_pct']:+6.1f})"
            )
        )
    print(
        f"{label:<44s} "
        + "  ".join(f"{c:<26s}" for c in cells)
        + (f"  [{len(failed)} failed]" if failed else ""),
        flush=True,
    )
    return table


def static_residual(pairs: list[PreparedPair], model: str, alpha: float) -> None:
    """H6: add the quasi-static wall rise of modes 2.. (1 - 2/(xi1^2 - 1) = 16 % of
    R a_h/g, the residual-flexibility correction of modal truncation) to mode 1."""
    from sloshlab.analysis.compare import compare
    from sloshlab.analysis.series import Series
    from sloshlab.sloshing import bessel_roots, predict

    c = Container(alpha=alpha)
    xi = float(bessel_roots(1)[0])
    frac = 1.0 - 2.0 / (xi**2 - 1.0)
    gam = c.mode(1).gamma_nl if model.startswith("NL") else c.mode(1).gamma_l
    rows = []
    for p in pairs:
        r = predict(p.motion, c, model)
        u = p.motion.model_inputs()
        vec = gam * r.states[:, :2] - frac * c.radius * u[:, :2] / c.g
        eta = np.hypot(vec[:, 0], vec[:, 1])
        res = compare(
            p.measured,
            [Series(r.t, eta, model, p.name)],
            window=p.window,
            motion=p.span,
            name=p.name,
        ).results[0]
        rows.append(
            {
                "model": model,
                "motion": p.name,
                "family": p.family,
                "E_pct": res.scores.peak_error_pct,
            }
        )
    t = {r["family"]: r for r in family_table(rows)}
    cells = "  ".join(
        f"{t[f]['median_abs_E_pct']:5.1f}/{t[f]['mean_abs_E_pct']:5.1f}/{t[f]['max_abs_E_pct']:5.1f}"
        f" ({t[f]['signed_mean_E_pct']:+6.1f})    "
        for f in (*FAMILIES, "all")
    )
    print(f"{model + f' alpha {alpha} + static rest {frac:.3f}':<44s} {cells}")


def peaks(pairs: list[PreparedPair]) -> None:
    """Measured peak |eta| per family and the vision noise's own peak bias."""
    from scipy.signal import savgol_filter

    print("\n## measured peaks and the peak bias of the camera noise")
    for fam in FAMILIES:
        pk, bias = [], []
        for p in pairs:
            if p.family != fam:
                continue
            t, eta = p.measured.t, np.abs(p.measured.eta)
            sel = (t >= p.window[0] + 0) & (
                t <= p.window[1] + 30
            )  # camera clock differs
            raw = float(np.max(eta))
            # 7-frame (0.12 s) quadratic smoothing keeps a 3 Hz crest (period 20 frames)
            smooth = float(np.max(np.abs(savgol_filter(p.measured.eta, 7, 2))))
            pk.append(raw * 1e3)
            bias.append(100.0 * (raw - smooth) / smooth)
            del sel
        print(
            f"{fam:<14s} measured peak {np.median(pk):5.1f} mm (range {min(pk):.1f}-"
            f"{max(pk):.1f}); raw vs smoothed peak +{np.median(bias):.2f} % "
            f"(max {max(bias):.2f} %)"
        )


def main(dataset: str) -> None:
    pairs = prepare_pairs(dataset)
    c0 = Container()
    print(
        f"{len(pairs)} motions; theory omega = {c0.mode(1).omega:.3f} rad/s, "
        f"zeta = {c0.mode(1).zeta:.5f}"
    )
    head = "  ".join(f"{f:<26s}" for f in (*FAMILIES, "pooled"))
    print(f"{'experiment (median/mean/max |E%| (signed))':<44s} {head}")
    print("\n## baseline")
    for m in ("NL2", "NL1", "L2", "P2", "multimode"):
        run(pairs, m, m, c0)

    print("\n## H1 liquid yaw coupling (none / viscous lag / follows)")
    run(pairs, "NL2 (liquid yaw none)", "NL2", c0)
    run(pairs, "NLk drag 0.1 (follows in ~7 ms)", "NLk", c0)
    run(pairs, "NLk drag viscous (tau 520 s)", "NLk", Container(drag=c0.drag_viscous))
    run(pairs, "L2 (none)", "L2", c0)
    run(pairs, "Lk drag 0.1 (follows)", "Lk", c0)
    run(pairs, "PYX (pendulum, yaw none)", "PYX", c0)
    run(pairs, "P1 (pendulum, lag 0.1)", "P1", c0)
    run(pairs, "P1 drag viscous", "P1", Container(drag=c0.drag_viscous))
    run(pairs, "P2 (pendulum, follows)", "P2", c0)

    print("\n## H2 nonlinear stiffness alpha_hat and its normalisation (NL2)")
    for a in (0.0, 0.1, 0.2, 0.3, 0.58, 1.0):
        run(pairs, f"NL2 alpha = {a}", "NL2", Container(alpha=a))
    run(
        pairs,
        "NL2 alpha 0.58 unnormalised (1/m^2)",
        "NL2",
        Container(alpha=0.58, alpha_normalised=False),
    )
    run(pairs, "NL2 alpha 0.58 w = 1.5", "NL2", Container(alpha=0.58, w=1.5))

    print("\n## H3 damping: theory 0.00514 vs F/T free decay 0.0067 (omega 19.05)")
    for m in ("NL2", "L2", "P2", "multimode"):
        run(pairs, f"{m} zeta 0.0067", m, Container(zeta=0.0067))
        run(
            pairs,
            f"{m} zeta 0.0067, omega 19.05",
            m,
            Container(zeta=0.0067, omega=19.05),
        )

    print("\n## H4 pivot / mass height under an offset rotation (tilting forms)")
    for mh in ("potential", "abramson", 0.0, 0.08):
        run(pairs, f"NLtilt mass_height {mh}", "NLtilt", Container(mass_height=mh))
    for ch in (0.0, 0.1):
        run(pairs, f"Ptilt centre_height {ch}", "Ptilt", c0, {"centre_height": ch})

    print("\n## H5 higher modes (linear multimode) and the pendulum heights")
    for n in (1, 2, 3, 5):
        run(
            pairs,
            f"multimode n_modes {n}",
            "multimode",
            Container(n_modes=max(n, 3)),
            {"n_modes": n},
        )
    for h in ("tan", "rad", "vert"):
        run(pairs, f"P2 height {h}", "P2", c0, {"height": h})
    run(pairs, "NL2 height gamma_l", "NL2", c0, {"height": "gamma_l"})
    run(pairs, "L2 height gamma_nl", "L2", c0, {"height": "gamma_nl"})

    print("\n## H6 quasi-static rise of the truncated modes (residual flexibility)")
    static_residual(pairs, "NL2", 0.58)
    static_residual(pairs, "L2", 0.58)

    print("\n## H7 height gain x stiffness: NL2 with gamma_L and a larger alpha_hat")
    for a in (0.58, 1.0, 1.5, 2.0):
        run(
            pairs,
            f"NL2 gamma_l alpha {a}",
            "NL2",
            Container(alpha=a),
            {"height": "gamma_l"},
        )

    peaks(pairs)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/work/shared/data/matrix")
