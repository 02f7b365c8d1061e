"""End-to-end measurement on synthetic two-camera videos with known ground truth."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

pytestmark = [pytest.mark.vision, pytest.mark.slow]


def _rms(m: Any, ex: Any) -> float:
    err = m.eta - ex.eta(m.t)  # the left clock is the master clock of the renderer
    # at most the outlier test's frame at the renderer's one-frame start step is NaN
    ok = np.isfinite(err)
    assert ok.sum() >= err.size - 2
    return float(np.sqrt(np.mean(err[ok] ** 2)))


def test_default_method_height_rms_below_half_a_millimetre(
    measured: Any, experiment: Any
) -> None:
    assert _rms(measured, experiment) <= 0.5e-3
    # the peak itself (the figure the model comparison uses) within 10 %
    true_peak = experiment.eta(measured.t).max()
    assert abs(np.nanmax(measured.eta) - true_peak) < 0.1 * true_peak
    assert measured.method == "plane"
    assert all(f in ("", "spike") for f in measured.flags)
    ok = np.isfinite(measured.eta)
    assert np.all(measured.confidence[ok] > 0.5)


def test_peak_direction_follows_the_surface_tilt(
    measured: Any, experiment: Any
) -> None:
    s = experiment.slopes(measured.t)
    big = experiment.eta(measured.t) > 3e-3
    true_dir = np.arctan2(s[big, 1], s[big, 0])
    meas_dir = np.arctan2(measured.peak[big, 1], measured.peak[big, 0])
    d = np.angle(np.exp(1j * (meas_dir - true_dir)))
    assert np.degrees(np.abs(d)).max() < 10.0
    np.testing.assert_allclose(
        np.hypot(measured.peak[:, 0], measured.peak[:, 1])[big],
        experiment.rig.radius,
        rtol=1e-9,
    )


def test_real_frame_timestamps_and_sync(measured: Any, experiment: Any) -> None:
    dt = np.diff(measured.t)
    np.testing.assert_allclose(dt, 1001 / 60000, rtol=0, atol=2e-6)  # 59.94 fps, not 60
    assert abs(measured.info["fps"]["left"] - 60000 / 1001) < 1e-6
    assert abs(measured.sync_offset - experiment.offset) <= 1e-4
    # output starts where both cameras record: the first left frame after the right's start
    assert experiment.offset <= measured.t[0] < experiment.offset + 1001 / 60000


def test_marker_poses_and_rest_level(measured: Any, experiment: Any) -> None:
    rig = experiment.rig
    for side in ("left", "right"):
        T_true = getattr(rig, f"marker2cam_{side}")
        T = measured.poses[side].marker2cam
        c_true = -T_true[:3, :3].T @ T_true[:3, 3]
        c = -T[:3, :3].T @ T[:3, 3]
        # camera centre: a 31-px marker at 640x360 gives ~4 mm, mostly along the line of
        # sight (the 960x540 lab-pose test in test_cameras asks for 2 mm); the height
        # is rest-subtracted, so this offset hardly reaches eta
        assert np.linalg.norm(c - c_true) < 6e-3
        cos = (np.trace(T[:3, :3].T @ T_true[:3, :3]) - 1) / 2
        assert np.degrees(np.arccos(min(1.0, cos))) < 1.5
        assert measured.poses[side].reprojection_error < 1.0
    assert abs(measured.rest_level - rig.fill_height) < 2e-3


def test_thesis_method_is_biased_with_cameras_above_the_surface(
    experiment: Any, measured: Any
) -> None:
    """The highest pixel of each camera is a different point of the far contact line."""
    from sloshlab.vision.measure import measure_experiment

    th = measure_experiment(experiment.directory, method="thesis")
    true = experiment.eta(th.t)
    assert (
        np.nanmax(th.eta) < 0.75 * true.max()
    )  # peak under-estimated by more than 25 %
    rms_thesis = _rms(th, experiment)
    assert rms_thesis > 1.5e-3
    assert rms_thesis > 4 * _rms(measured, experiment)
    moving = true > 3e-3
    assert np.median(th.info["ray_gap"][moving]) > 1e-3  # the rays do not meet


def test_lighting_ramp(ramp_experiment: Any) -> None:
    """The light dims and turns blue as the robot moves (the thesis' Lemniscate failure)."""
    from sloshlab.vision.measure import measure_experiment

    ours = measure_experiment(ramp_experiment.directory)
    assert _rms(ours, ramp_experiment) <= 0.5e-3
    fixed = measure_experiment(ramp_experiment.directory, thresholds="thesis")
    err = fixed.eta - ramp_experiment.eta(fixed.t)
    late = fixed.t > 3.0
    # fixed thresholds lose the edge: 4 mm off at the end. The lost edge is mostly a
    # level drop, which the rest level does not read as height; the fitted level did,
    # centimetres off (issue 15, session 3)
    assert np.nanmax(np.abs(err[late])) > 3e-3
    old = measure_experiment(
        ramp_experiment.directory, thresholds="thesis", level="fit"
    )
    err_old = old.eta - ramp_experiment.eta(old.t)
    assert np.nanmax(np.abs(err_old[late])) > 10e-3


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _edit_setup(d: Path, fn: Any) -> None:
    p = d / "setup.yaml"
    data = yaml.safe_load(p.read_text())
    fn(data)
    p.write_text(yaml.safe_dump(data))


def test_dropped_frames_are_flagged(tmp_path: Path, rig: Any) -> None:
    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.synthetic import write_synthetic_experiment

    ex = write_synthetic_experiment(
        tmp_path,
        rig=rig,
        duration=2.0,
        offset=0.05,
        seed=4,
        drop_right_frames=(80, 81, 82),
    )
    m = measure_experiment(ex.directory)
    assert m.info["dropped_frames"] == {"left": 0, "right": 1}
    flagged = np.array(["right_gap" in f for f in m.flags])
    assert 2 <= flagged.sum() <= 5
    # the flagged frames are those whose right-camera interpolation spans the gap
    t_gap0, t_gap1 = ex.t_right[79] + ex.offset, ex.t_right[80] + ex.offset
    assert np.all((m.t[flagged] > t_gap0) & (m.t[flagged] < t_gap1))
    # measured by the left camera alone there (only outlier-test frames are NaN)
    assert np.isfinite(m.eta[["spike" not in f for f in m.flags]]).all()
    assert np.all(m.confidence[flagged] < 0.5 * np.median(m.confidence))
    assert _rms(m, ex) <= 0.5e-3


def test_weak_audio_correlation_is_refused(tmp_path: Path, rig: Any) -> None:
    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.sync import SyncError
    from sloshlab.vision.synthetic import write_synthetic_experiment

    ex = write_synthetic_experiment(
        tmp_path, rig=rig, duration=1.0, right_audio_seed=99
    )
    with pytest.raises(SyncError, match="too weak: peak z-score"):
        measure_experiment(ex.directory)


def test_no_audio_is_an_error_but_a_given_offset_works(
    tmp_path: Path, rig: Any
) -> None:
    from sloshlab.errors import DataFileError
    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.synthetic import write_synthetic_experiment

    ex = write_synthetic_experiment(
        tmp_path, rig=rig, duration=1.0, offset=0.1, audio=False
    )
    with pytest.raises(
        DataFileError, match="right.mp4 has no audio track|left.mp4 has no audio"
    ):
        measure_experiment(ex.directory)
    _edit_setup(ex.directory, lambda d: d.update(sync={"offset_s": 0.1}))
    m = measure_experiment(ex.directory)
    assert m.sync_offset == 0.1 and np.isnan(m.sync_zscore)
    assert np.isfinite(m.eta[["spike" not in f for f in m.flags]]).all()


def test_marker_not_found(tmp_path: Path, experiment: Any) -> None:
    from sloshlab.errors import CalibrationError
    from sloshlab.vision.measure import measure_experiment

    d = _copy(experiment.directory, tmp_path / "e")
    _edit_setup(d, lambda s: s["marker"].update(id=5))
    with pytest.raises(CalibrationError, match=r"marker id 5 .* found in 0 of 20"):
        measure_experiment(d)


@pytest.mark.parametrize(
    ("shift", "match"),
    [
        ([0.0, 0.0, -0.5], "container not found|behind the camera"),
        ([0.03, 0.0, 0.0], "container not found"),
    ],
)
def test_container_not_found(
    tmp_path: Path, experiment: Any, shift: list[float], match: str
) -> None:
    from sloshlab.errors import CalibrationError
    from sloshlab.vision.measure import measure_experiment

    d = _copy(experiment.directory, tmp_path / "e")

    def move(s: dict[str, Any]) -> None:
        b = s["container"]["bottom_center_in_marker_m"]
        s["container"]["bottom_center_in_marker_m"] = [
            b[i] + shift[i] for i in range(3)
        ]

    _edit_setup(d, move)
    with pytest.raises(CalibrationError, match=match):
        measure_experiment(d)


def test_resolution_mismatches(
    tmp_path: Path, experiment: Any, lab_intrinsics: Any
) -> None:
    from sloshlab.errors import DataFileError
    from sloshlab.vision.cameras import write_intrinsics
    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.synthetic import default_rig, write_synthetic_experiment

    d = _copy(experiment.directory, tmp_path / "e")
    write_intrinsics(
        d / "left.yaml", lab_intrinsics
    )  # 1920x1080 intrinsics, 640x360 video
    with pytest.raises(
        DataFileError, match=r"left.mp4 is 640x360 but its intrinsics .* 1920x1080"
    ):
        measure_experiment(d)
    small = write_synthetic_experiment(
        tmp_path / "small",
        rig=default_rig(320, 180),
        duration=0.3,
        audio=False,
        supersampling=1,
    )
    d2 = _copy(experiment.directory, tmp_path / "e2")
    shutil.copy(small.directory / "right.mp4", d2 / "right.mp4")
    with pytest.raises(DataFileError, match="different resolutions"):
        measure_experiment(d2)


def test_setup_errors_name_the_key(tmp_path: Path, experiment: Any) -> None:
    from sloshlab.errors import DataFileError
    from sloshlab.vision.measure import read_setup

    d = _copy(experiment.directory, tmp_path / "e")
    _edit_setup(d, lambda s: s["container"].pop("radius_m"))
    with pytest.raises(DataFileError, match=r"missing key container\.radius_m"):
        read_setup(d / "setup.yaml")
    _edit_setup(d, lambda s: s["container"].update(radius_m=-1))
    with pytest.raises(DataFileError, match=r"container\.radius_m must be a positive"):
        read_setup(d / "setup.yaml")
    _edit_setup(
        d,
        lambda s: (
            s["container"].update(radius_m=0.049)
            or s["cameras"]["left"].update(video="nope.mp4")
        ),
    )
    with pytest.raises(
        DataFileError, match=r"cameras\.left\.video file .*nope\.mp4 does not exist"
    ):
        read_setup(d / "setup.yaml")
    with pytest.raises(DataFileError, match="does not exist"):
        read_setup(tmp_path / "none.yaml")


def test_fisheye_cameras_end_to_end(tmp_path: Path, rig: Any) -> None:
    """The same rig through a fisheye lens model (k1..k4), written to model: fisheye."""
    import dataclasses

    from sloshlab.vision.cameras import CameraIntrinsics, read_intrinsics
    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.synthetic import write_synthetic_experiment

    fe = CameraIntrinsics(
        rig.intrinsics.camera_matrix,
        np.array([0.06, -0.02, 0.005, -0.001]),
        640,
        360,
        "fisheye",
    )
    ex = write_synthetic_experiment(
        tmp_path, rig=dataclasses.replace(rig, intrinsics=fe), duration=2.5, seed=5
    )
    assert read_intrinsics(ex.directory / "left.yaml").model == "fisheye"
    m = measure_experiment(ex.directory)
    assert _rms(m, ex) <= 0.5e-3


def test_manual_crop_override(tmp_path: Path, experiment: Any, measured: Any) -> None:
    from sloshlab.errors import DataFileError
    from sloshlab.vision.measure import measure_experiment, read_setup

    d = _copy(experiment.directory, tmp_path / "e")
    crop = [int(v) for v in measured.info["crop"]["left"]]
    crop[0] += 4  # a slightly different, user-chosen crop
    _edit_setup(d, lambda s: s["cameras"]["left"].update(crop=crop))
    m = measure_experiment(d)
    assert list(m.info["crop"]["left"]) == crop
    assert _rms(m, experiment) <= 0.5e-3
    _edit_setup(d, lambda s: s["cameras"]["left"].update(crop=[10, 10, 5, 50]))
    with pytest.raises(DataFileError, match="crop needs x0 < x1"):
        read_setup(d / "setup.yaml")
