"""Issue 11 H9 precondition: do the RotDec series swirl, and does NL2 cut swirl harder?

The remaining hypothesis for the RotDec under-prediction is nonlinear mode coupling /
swirl (Faltinsen-type nonlinear multimodal theory). Before (and independently of) a full
Narimanov-Moiseev modal system, this script measures on the 18 lab series, with the
models as they are (nothing fitted):

* ``kappa``: the swirl ratio of the linear first-mode response (L2, states ``q``,
  ``q'`` in the non-yawing model frame) over the scored window,
  ``kappa = 2 w (q x q') / (w^2 |q|^2 + |q'|^2)``, weighted by that energy
  (1 = pure swirl in the forcing-free sense, 0 = planar standing wave, sign = sense).
  Reported: the energy-weighted mean of ``|kappa|`` and ``|kappa|`` at the L2 peak.
* ``nl_cut``: NL2 peak / NL2 peak with ``linear=True`` (same gamma_NL height): how much
  the SMD's nonlinearity lowers the peak of this motion.
* E% of NL2 and L2 (signed), and their correlation with ``kappa`` over the 18 series.

Run: .venv/bin/python docs/notes/experiments/issue11_swirl.py   (~20 s)
"""

import numpy as np

from sloshlab.campaign.validation import prepare_pairs, score_prepared
from sloshlab.sloshing import Container, predict

pairs = prepare_pairs("/work/shared/data/matrix")
c = Container()
w = c.mode(1).omega
rows = []
for p in pairs:
    lo, hi = p.window
    l2 = predict(p.motion, c, "L2")
    sel = (l2.t >= lo) & (l2.t <= hi)
    qx, qy, vx, vy = (l2.states[sel, i] for i in range(4))
    en = w * w * (qx * qx + qy * qy) + vx * vx + vy * vy
    kap = 2.0 * w * (qx * vy - qy * vx) / np.maximum(en, 1e-30)
    k_mean = float(np.sum(np.abs(kap) * en) / np.sum(en))
    k_peak = float(abs(kap[int(np.argmax(l2.eta[sel]))]))
    nl = predict(p.motion, c, "NL2").eta[sel].max()
    lin = predict(p.motion, c, "NL2", linear=True).eta[sel].max()
    e_nl2 = score_prepared(p, c, "NL2").scores.peak_error_pct
    e_l2 = score_prepared(p, c, "L2").scores.peak_error_pct
    rows.append((p.family, p.name, k_mean, k_peak, nl / lin, e_nl2, e_l2))
    print(
        f"{p.name:<30s} {p.family:<13s} |kappa| mean {k_mean:4.2f} at peak {k_peak:4.2f}"
        f"  nl_cut {nl / lin:4.2f}  E% NL2 {e_nl2:+6.1f}  L2 {e_l2:+6.1f}"
    )
arr = np.array([r[2:] for r in rows])
print(
    f"corr(|kappa| mean, E_NL2) = {np.corrcoef(arr[:, 0], arr[:, 3])[0, 1]:+.2f}; "
    f"corr(|kappa| mean, E_L2) = {np.corrcoef(arr[:, 0], arr[:, 4])[0, 1]:+.2f}; "
    f"corr(nl_cut, E_NL2) = {np.corrcoef(arr[:, 2], arr[:, 3])[0, 1]:+.2f}"
)
for fam in ("Lemniscate", "RotDec", "TranslRotDec"):
    f = np.array([r[2:] for r in rows if r[0] == fam])
    print(
        f"{fam:<13s} median |kappa| mean {np.median(f[:, 0]):.2f} "
        f"(range {f[:, 0].min():.2f}-{f[:, 0].max():.2f}), at peak "
        f"{np.median(f[:, 1]):.2f}; median nl_cut {np.median(f[:, 2]):.2f} "
        f"(range {f[:, 2].min():.2f}-{f[:, 2].max():.2f})"
    )
for fam in ("Lemniscate", "RotDec", "TranslRotDec"):
    f = np.array([r[2:] for r in rows if r[0] == fam])
    print(
        f"{fam:<13s} within-family corr(|kappa| mean, E_NL2) = "
        f"{np.corrcoef(f[:, 0], f[:, 3])[0, 1]:+.2f}"
    )
