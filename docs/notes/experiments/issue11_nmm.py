"""Issue 11 H9: does nonlinear mode coupling (five-mode multimodal NMM) close the RotDec gap?

Scores NMM beside NL2 and multimode on the 18 lab series exactly as ``sloshlab
validate`` does (theory container, nothing fitted), and prints the per-family cells
median / mean / max |E%| (signed mean), plus NMM's exact small-amplitude limit
(multimode with one mode, "MM1"): the difference NMM - MM1 is what the nonlinear
mode coupling does.

Run: .venv/bin/python docs/notes/experiments/issue11_nmm.py   (~40 s on 2 cores)
"""

import warnings

import numpy as np

from sloshlab.campaign.validation import prepare_pairs, score_prepared
from sloshlab.sloshing import Container

warnings.simplefilter("ignore", UserWarning)
pairs = prepare_pairs("/work/shared/data/matrix")
c = Container()
models = ("NMM", "MM1", "NL2", "multimode")
#: MM1 = multimode with one mode: NMM's exact small-amplitude limit
options = {"MM1": ("multimode", {"n_modes": 1})}
err: dict[tuple[str, str], list[float]] = {}
for p in pairs:
    line = f"{p.name:<30s} {p.family:<13s}"
    for model in models:
        name, opts = options.get(model, (model, {}))
        e = score_prepared(p, c, name, predict_options=opts).scores.peak_error_pct
        err.setdefault((model, p.family), []).append(e)
        line += f" {model} {e:+6.1f}"
    print(line, flush=True)
print("model      Lemniscate              RotDec                  TranslRotDec")
for model in models:
    cells = []
    for fam in ("Lemniscate", "RotDec", "TranslRotDec"):
        e = np.array(err[(model, fam)])
        a = np.abs(e)
        cells.append(
            f"{np.median(a):4.1f} / {a.mean():4.1f} / {a.max():4.1f} ({e.mean():+5.1f})"
        )
    print(f"{model:<10s} " + "   ".join(cells))
