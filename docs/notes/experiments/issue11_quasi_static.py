"""Issue 11 H8: is RotDec a quasi-static family? Ratio of the quasi-static L2 height
(gamma_L |a_h| / omega^2) to the L2 peak, per motion, against E% of NL2 and L2.

Run: .venv/bin/python docs/notes/experiments/issue11_quasi_static.py
"""

import numpy as np

from sloshlab.campaign.validation import prepare_pairs, score_prepared
from sloshlab.sloshing import Container, predict

pairs = prepare_pairs("/work/shared/data/matrix")
c = Container()
m1 = c.mode(1)
rows = []
for p in pairs:
    l2 = predict(p.motion, c, "L2")
    u = p.motion.model_inputs()
    qs = m1.gamma_l * np.hypot(u[:, 0], u[:, 1]) / m1.omega**2  # quasi-static L2 height
    rho = qs.max() / l2.peak
    e_nl2 = score_prepared(p, c, "NL2").scores.peak_error_pct
    e_l2 = score_prepared(p, c, "L2").scores.peak_error_pct
    rows.append((p.family, p.name, rho, e_nl2, e_l2))
    print(
        f"{p.name:<28s} {p.family:<13s} quasi-static/L2 peak {rho:5.2f}  "
        f"E% NL2 {e_nl2:+6.1f}  L2 {e_l2:+6.1f}"
    )
r = np.array([x[2] for x in rows])
en = np.array([x[3] for x in rows])
el = np.array([x[4] for x in rows])
print(
    f"corr(rho, E_NL2) = {np.corrcoef(r, en)[0, 1]:.2f}, "
    f"corr(rho, E_L2) = {np.corrcoef(r, el)[0, 1]:.2f}"
)
for fam in ("Lemniscate", "RotDec", "TranslRotDec"):
    sel = [x[2] for x in rows if x[0] == fam]
    print(fam, f"median rho {np.median(sel):.2f}")
