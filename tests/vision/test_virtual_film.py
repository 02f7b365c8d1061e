"""The campaign's virtual film reads the rendered liquid without the rest bias (issue 15).

The film stage (``campaign.stages._film``) renders the executed motion over a liquid that
follows the multimode prediction and measures it with ``measure_experiment``, which takes
its rest plane from the first frames. The executed motion starts at t = 0, so without a
filmed rest lead-in that "rest" plane was a moving surface and every sample read
``R |slope - tilt of the first frames|``: +17.5 % at the peak and 1.44 mm RMS on the
``optimize --verify`` test motion (docs/notes/issue-15.md, Session 2b). The reference here
is the multimode prediction of the same joints, evaluated independently of the film.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from sloshlab.campaign import stages
from sloshlab.campaign.plan import WorkItem
from sloshlab.campaign.store import Store
from sloshlab.robots import Tool, fk, get_robot
from sloshlab.sloshing import Container, motion_from_ee, predict

pytest.importorskip("cv2")

_Q0 = (0.4, 0.0, -1.8, 0.0, -1.8, -0.4)
_TOOL = (0.0, 0.0, 0.08)
_R, _H = 0.049, 0.08


def _joints() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A base rotation of 0.12 rad in 0.7 s (quintic), held to 1.4 s: the container
    translates and yaws, and the liquid moves from the first sample on."""
    t = np.arange(0.0, 1.4 + 1e-9, 0.002)
    x = np.clip(t / 0.7, 0.0, 1.0)
    s = x**3 * (10 - 15 * x + 6 * x**2)
    q = np.asarray(_Q0) + np.outer(s, [0.12, 0.0, 0.0, 0.0, 0.0, 0.0])
    return t, q


@pytest.fixture(scope="module")
def filmed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("film")
    t, q = _joints()
    item = WorkItem(
        point=0,
        swept={},
        motion="m",
        robot="smartsix",
        tool_offset=_TOOL,
        radius=_R,
        fill_height=_H,
        models=("multimode",),
        backend="sim",
        safety_factor=1.0,
        move_duration=1.5,
        settle=0.6,
        residual_factor=1.0,
        window_factor=1.0,
        ee_csv=None,
        family=None,
        params={},
        start_q=_Q0,
        measured=None,
        film=True,
        out=str(out),
    )
    store = Store(Path(out) / "stages")
    store.save("execute", "exe", {"status": "ok"}, {"t": t, "q": q, "q_cmd": q})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # multimode's turning-axis note
        meta = stages._film(item, {"key": "exe"}, store)
        poses = fk(get_robot("smartsix"), q, tool=Tool.from_offset(_TOOL).flange2tcp)
        ref = predict(motion_from_ee(t, poses), Container(_R, _H), "multimode")
    got = store.load("film", meta["key"], count=False)
    assert got is not None
    return {"meta": meta, "t": got[1]["t"], "eta": got[1]["eta"], "ref": ref}


def test_film_is_on_the_motion_clock(filmed: dict[str, Any]) -> None:
    assert filmed["meta"]["status"] == "ok"
    t = filmed["t"]
    assert t[0] >= 0.0
    assert t[0] < 0.05  # the lead-in is dropped, the motion's start kept
    assert t[-1] == pytest.approx(1.4, abs=0.05)


def _errors(filmed: dict[str, Any]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    ref = filmed["ref"]
    truth = np.asarray(np.interp(filmed["t"], ref.t, ref.eta), np.float64)
    return np.asarray(filmed["eta"], np.float64) - truth, truth


def test_film_has_a_rest_reference(filmed: dict[str, Any]) -> None:
    """The fix itself: without the lead-in this motion (peak at 0.2 s, inside the rest
    frames) read 1-2 mm off on most samples; with it, the still liquid reads still."""
    err, truth = _errors(filmed)
    assert float(np.max(truth)) > 5e-3  # a real motion, not a still liquid
    assert abs(float(err[0])) < 0.4e-3  # t = 0: the liquid is still at rest
    assert float(np.sqrt(np.mean(err**2))) < 0.5e-3
    assert abs(float(np.max(filmed["eta"])) / float(np.max(truth)) - 1.0) < 0.1
    assert filmed["meta"]["measurement_rms_m"] < 0.5e-3


def test_film_meets_the_eta_rms_target(filmed: dict[str, Any]) -> None:
    # 0.17 mm with the rest level and a level per camera (issue 15, session 3); the
    # fitted level read 0.34 mm, a direction-dependent edge offset taken as height
    err, _ = _errors(filmed)
    assert float(np.sqrt(np.mean(err**2))) <= 0.3e-3


def test_film_meets_the_peak_target(filmed: dict[str, Any]) -> None:
    # -0.8 % with the rest level (issue 15, session 3); +7.2 % with the fitted level
    _, truth = _errors(filmed)
    bias = float(np.max(filmed["eta"])) / float(np.max(truth)) - 1.0
    assert abs(bias) <= 0.02
