"""The :class:`Measurement` result of :func:`sloshlab.vision.measure_experiment`.

Time, sloshing height, peak point, confidence, per-sample uncertainty and flags, with
its CSV writer and its figure.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._figures import new_figure, save_figure
from sloshlab.errors import CalibrationError
from sloshlab.vision.cameras import MarkerPose

__all__ = ["Measurement"]


@dataclass(frozen=True)
class Measurement:
    """Sloshing height measured from two videos.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time of each sample on the left video's clock, from its first frame [s].
    eta : ndarray, shape (n,)
        Sloshing height of the peak above the rest level [m]; NaN only where
        ``flags`` says why.
    peak : ndarray, shape (n, 3)
        Peak point in the container frame [m].
    confidence : ndarray, shape (n,)
        Per-frame confidence in [0, 1].
    flags : list of str
        Per-frame flags joined by ``|`` (empty if none): ``left_gap``/``right_gap``
        (dropped frames next to this one), ``one_camera``, ``no_liquid``,
        ``few_points``; the outlier tests ``spike`` (inconsistent with the neighbouring
        frames, :mod:`sloshlab.vision.quality`) and ``cameras_disagree`` (the two
        cameras' single-camera fits disagree beyond their rest scatter): such frames
        have ``eta``, ``eta_u`` and ``peak`` NaN.
    method : str
        ``"model"``, ``"plane"`` or ``"thesis"``.
    sync_offset : float
        ``t_left - t_right`` used [s].
    sync_zscore : float
        Peak z-score of the audio correlation (NaN if the offset was given).
    rest_level : float
        Rest liquid height above the container bottom measured at rest [m].
    poses : dict
        ``MarkerPose`` per camera.
    info : dict
        Other diagnostics (crops, thresholds, dropped frames, ray gaps, ``quality``:
        the outlier masks, bounds and the calibration term of ``eta_u``).
    eta_u : ndarray, shape (n,)
        Standard uncertainty of ``eta`` [m]: the root sum of squares of the plane fit's
        propagated covariance (the ray gap / 2 for the thesis method), half the two
        cameras' disagreement (their typical disagreement where one camera is missing)
        and the marker reprojection error as a length at the container.
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    peak: NDArray[np.float64]
    confidence: NDArray[np.float64]
    flags: list[str]
    method: str
    sync_offset: float
    sync_zscore: float
    rest_level: float
    poses: dict[str, MarkerPose] = field(repr=False)
    info: dict[str, Any] = field(repr=False)
    eta_u: NDArray[np.float64] = field(repr=False, default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        if self.eta_u.shape != self.eta.shape:
            object.__setattr__(self, "eta_u", np.full(self.eta.shape, np.nan))

    @property
    def outliers(self) -> dict[str, int]:
        """Number of frames flagged by each outlier test (``spike``, ``cameras_disagree``)."""
        out = {}
        for key in ("spike", "cameras_disagree"):
            out[key] = sum(key in f.split("|") for f in self.flags)
        return out

    def filled(
        self, max_gap: float = 0.25
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(t, eta)`` on the regular camera clock, NaN samples interpolated linearly.

        The outlier frames (and any other NaN) inside the series are filled from their
        neighbours, so the clock stays regular for the model comparison; leading and
        trailing NaN samples are dropped.

        Parameters
        ----------
        max_gap : float
            Longest run of NaN samples that may be filled [s].

        Raises
        ------
        CalibrationError
            Fewer than two valid samples, or a hole longer than ``max_gap`` (the time
            named).
        """
        ok = np.flatnonzero(np.isfinite(self.eta))
        if ok.size < 2:
            msg = "the measurement has fewer than two valid heights"
            raise CalibrationError(msg)
        t = self.t[ok[0] : ok[-1] + 1]
        eta = self.eta[ok[0] : ok[-1] + 1]
        good = np.isfinite(eta)
        gaps = np.diff(t[good])
        if gaps.size and gaps.max() > max_gap:
            k = int(np.argmax(gaps))
            msg = (
                f"the measurement has no valid height for {gaps[k]:.3f} s after "
                f"t = {t[good][k]:.3f} s (more than {max_gap} s to fill)"
            )
            raise CalibrationError(msg)
        return t.copy(), np.interp(t, t[good], eta[good])

    def peak_eta(self) -> float:
        """Return the series' largest eta from unflagged-outlier frames [m] (NaN if none)."""
        ok = np.isfinite(self.eta)
        return float(self.eta[ok].max()) if ok.any() else float("nan")

    def to_csv(self, path: str | Path) -> None:
        """Write ``t,eta,eta_u,peak_x,peak_y,peak_z,confidence,flags`` (SI units: s, m)."""
        with Path(path).open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(
                [
                    "t",
                    "eta",
                    "eta_u",
                    "peak_x",
                    "peak_y",
                    "peak_z",
                    "confidence",
                    "flags",
                ]
            )
            for i in range(self.t.size):
                w.writerow(
                    [
                        f"{self.t[i]:.6f}",
                        _fmt(self.eta[i]),
                        _fmt(self.eta_u[i]),
                        _fmt(self.peak[i, 0]),
                        _fmt(self.peak[i, 1]),
                        _fmt(self.peak[i, 2]),
                        f"{self.confidence[i]:.3f}",
                        self.flags[i],
                    ]
                )

    def plot(self, path: str | Path) -> None:
        """Save a PNG of eta(t) [mm] with the low-confidence samples marked."""
        fig, ax = new_figure(
            2, 1, figsize=(9, 5), sharex=True, purpose="Measurement.plot"
        )
        ax[0].plot(self.t, self.eta * 1e3, lw=1)
        ax[0].fill_between(
            self.t,
            (self.eta - self.eta_u) * 1e3,
            (self.eta + self.eta_u) * 1e3,
            alpha=0.3,
            lw=0,
            label="± eta_u",
        )
        low = self.confidence < 0.5
        ax[0].plot(
            self.t[low], self.eta[low] * 1e3, "r.", ms=3, label="confidence < 0.5"
        )
        ax[0].set_ylabel("eta [mm]")
        ax[0].set_title(f"sloshing height ({self.method} method)")
        ax[0].legend(loc="upper right")
        ax[1].plot(self.t, self.confidence, lw=1)
        ax[1].set_ylabel("confidence")
        ax[1].set_xlabel("t [s]")
        fig.tight_layout()
        save_figure(fig, path, dpi=120)


def _fmt(x: float) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.6f}"
