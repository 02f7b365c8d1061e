"""Issue 11 item 4: the Tilt motions from two start configurations.

The lab scripts (``trajPlanMatrixTilting`` / ``CfrMSDvsPTilting``) start TRD/Tilt_TRD at
q0 = [0.4, 0, -1.8, 0, -1.8, -0.4]; the stored joint files start at their own first
row. Both are predicted; the two quoted Tilt peaks of the reference
(sloshing_models.md §8.1: Tilt_TRD_2D_0.3m_2.5s_30deg 53.25 mm, Tilt_RD_3D_0.3m_6.5s_30deg
48.07 mm) are the check. Run from the repository root::

    .venv/bin/python docs/notes/experiments/issue11_tilt_start.py [DATASET]
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

from sloshlab.campaign.validation import motion_span_from_ee_csv
from sloshlab.robots import get_robot
from sloshlab.sloshing import Container, motion_from_ee_csv, predict

LAB_SCRIPT_Q0 = (0.4, 0.0, -1.8, 0.0, -1.8, -0.4)
QUOTED = {"Tilt_TRD_2D_0.3m_2.5s_30deg": 53.25, "Tilt_RD_3D_0.3m_6.5s_30deg": 48.07}
MODELS = ("Ltilt", "NLtilt", "Ptilt", "multimode", "Ptilt_planar")


def main(dataset: str) -> None:
    root = Path(dataset) / "motions/validation_2024"
    names = sorted(p.stem for p in (root / "ee").glob("Tilt_TRD_*.csv"))
    names.append("Tilt_RD_3D_0.3m_6.5s_30deg")
    c = Container()
    print(
        f"{'motion':<30s} {'start':<10s} "
        + " ".join(f"{m:>12s}" for m in MODELS)
        + "   measured"
    )
    for name in names:
        ee = root / "ee" / f"{name}.csv"
        q_file = np.loadtxt(
            root / "joint" / f"{name}_joint.csv", delimiter=";", max_rows=1
        )
        # the lab's joint files store q3 + 90 deg (RobotModel.joint_file_offset)
        q_file = q_file[-6:] - get_robot("smartsix").joint_file_offset
        start, end = motion_span_from_ee_csv(ee)
        starts = [("joint file", tuple(q_file))]
        if name.startswith("Tilt_TRD"):
            starts.append(("lab script", LAB_SCRIPT_Q0))
        for label, q0 in starts:
            m = motion_from_ee_csv(ee, q0=q0)
            m = m.extended(end + (end - start) - float(m.t[0]))
            peaks = []
            for model in MODELS:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    peaks.append(predict(m, c, model).peak * 1e3)
            meas = QUOTED.get(name)
            tail = (
                ""
                if meas is None
                else f"   {meas:.2f} (E% "
                + ", ".join(f"{100 * (p - meas) / meas:+.0f}" for p in peaks)
                + ")"
            )
            print(
                f"{name:<30s} {label:<10s} "
                + " ".join(f"{p:12.1f}" for p in peaks)
                + tail
            )
        print(f"{'':<30s} q0 file = {np.round(q_file, 4).tolist()}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/work/shared/data/matrix")
