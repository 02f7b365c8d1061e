"""Debug images of a measurement: what the pipeline saw, frame by frame.

:func:`write_debug` decodes the two videos once more and, for the frames that matter
(the outliers and the largest ``eta_u`` first, then evenly spaced ones), draws on the
crop of each camera:

* the detected upper-edge points (green),
* the fitted surface's contact line on the wall, projected through the camera (red),
* the peak point (yellow) and the frame's time, eta, eta_u and flags.

It writes one ``frame_<k>.png`` per chosen frame (left | right) and a
``contact_sheet.png`` of the worst frames, so a person can see when segmentation fails.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sloshlab._optional import require
from sloshlab.errors import ConfigError

__all__ = ["DebugFiles", "frame_badness", "write_debug"]


def _cv2() -> Any:
    return require("cv2", extra="vision", purpose="sloshlab.vision.debug")


class DebugFiles:
    """Paths written by :func:`write_debug`.

    Attributes
    ----------
    frames : list of Path
        One overlay per chosen sample.
    contact_sheet : Path
        Grid of the worst frames.
    samples : list of int
        The measurement samples drawn, worst first.
    """

    def __init__(
        self, frames: list[Path], contact_sheet: Path, samples: list[int]
    ) -> None:
        self.frames = frames
        self.contact_sheet = contact_sheet
        self.samples = samples


def frame_badness(measurement: Any) -> NDArray[np.float64]:
    """Sort key per sample, larger is worse: outliers and missing heights, then ``eta_u``.

    Parameters
    ----------
    measurement : Measurement

    Returns
    -------
    ndarray, shape (n,)
        ``inf`` for frames without a height (flagged), else ``eta_u`` [m] (0 if NaN).
    """
    eta = np.asarray(measurement.eta)
    u = np.nan_to_num(np.asarray(measurement.eta_u), nan=0.0)
    return np.where(np.isfinite(eta), u, np.inf)


def _wall_line(
    coef: NDArray[np.float64], radius: float, n: int = 120
) -> NDArray[np.float64]:
    th = np.linspace(0.0, 2 * np.pi, n)
    x, y = radius * np.cos(th), radius * np.sin(th)
    z = coef[0] + coef[1] * x + coef[2] * y
    return np.stack([x, y, z], axis=1)


def _project(track: dict[str, Any], pts: NDArray[np.float64]) -> NDArray[np.float64]:
    c2cam = np.linalg.inv(track["cam2container"])
    pc = pts @ c2cam[:3, :3].T + c2cam[:3, 3]
    pc = pc[pc[:, 2] > 1e-3]
    if pc.size == 0:
        return np.zeros((0, 2))
    return np.asarray(track["intrinsics"].project(pc), dtype=np.float64)


def _draw(
    img: NDArray[np.uint8],
    track: dict[str, Any],
    k: int,
    coef: NDArray[np.float64] | None,
    peak: NDArray[np.float64],
    radius: float,
    label: str,
) -> NDArray[np.uint8]:
    cv2 = _cv2()
    x0, y0, x1, y1 = track["roi"]
    pad = max(8, (x1 - x0) // 10)
    H, W = img.shape[:2]
    bx0, by0 = max(x0 - pad, 0), max(y0 - pad, 0)
    bx1, by1 = min(x1 + pad, W), min(y1 + pad, H)
    out = np.ascontiguousarray(img[by0:by1, bx0:bx1].copy())
    scale = max(1, int(round(360 / max(out.shape[0], 1))))
    if scale > 1:
        out = cv2.resize(out, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)

    def pix(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.int32]:
        return (
            np.stack(
                [(u - bx0 + 0.5) * scale - 0.5, (v - by0 + 0.5) * scale - 0.5], axis=-1
            )
            .round()
            .astype(np.int32)
        )

    e = np.asarray(track["edges"][k], dtype=np.float64)
    ok = np.isfinite(e)
    for p in pix(np.asarray(track["u_cols"])[ok], e[ok]):
        cv2.circle(out, (int(p[0]), int(p[1])), 1, (0, 255, 0), -1)
    if coef is not None and np.all(np.isfinite(coef)):
        uv = _project(track, _wall_line(coef, radius))
        if uv.shape[0] > 1:
            cv2.polylines(
                out,
                [pix(uv[:, 0], uv[:, 1]).reshape(-1, 1, 2)],
                False,
                (0, 0, 255),
                1,
                cv2.LINE_AA,
            )
    if np.all(np.isfinite(peak)):
        uv = _project(track, peak[None])
        if uv.shape[0]:
            p = pix(uv[:, 0], uv[:, 1])[0]
            cv2.circle(out, (int(p[0]), int(p[1])), 5, (0, 255, 255), 1, cv2.LINE_AA)
    top = np.asarray(track["top"][k], dtype=np.float64)
    if np.all(np.isfinite(top)):
        p = pix(top[:1], top[1:])[0]
        cv2.drawMarker(
            out, (int(p[0]), int(p[1])), (255, 0, 255), cv2.MARKER_CROSS, 9, 1
        )
    cv2.putText(out, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3)
    cv2.putText(out, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
    return out


def _hstack(images: list[NDArray[np.uint8]]) -> NDArray[np.uint8]:
    cv2 = _cv2()
    h = max(i.shape[0] for i in images)
    rs = [
        cv2.resize(i, (max(1, round(i.shape[1] * h / i.shape[0])), h))
        if i.shape[0] != h
        else i
        for i in images
    ]
    return np.concatenate(rs, axis=1)


def write_debug(
    measurement: Any,
    folder: str | Path,
    *,
    n_worst: int = 12,
    n_even: int = 6,
) -> DebugFiles:
    """Write per-frame overlays and a contact sheet of the worst frames.

    Parameters
    ----------
    measurement : Measurement
        From :func:`~sloshlab.vision.measure.measure_experiment` (its ``info`` holds the
        per-frame edges and the camera models).
    folder : str or Path
        Output folder (created).
    n_worst : int
        Frames with the largest :func:`frame_badness` to draw (and put on the sheet).
    n_even : int
        Evenly spaced frames drawn as well, for reference.

    Returns
    -------
    DebugFiles
    """
    cv2 = _cv2()
    from sloshlab.vision.video import iter_frames

    m = measurement
    tracks = m.info.get("tracks")
    if tracks is None:
        msg = (
            "the measurement carries no per-frame tracks (not from measure_experiment)"
        )
        raise ConfigError(msg)
    if n_worst < 1 or n_even < 0:
        msg = f"n_worst must be >= 1 and n_even >= 0, got {n_worst}, {n_even}"
        raise ConfigError(msg)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    n = m.t.size
    bad = frame_badness(m)
    worst = [int(k) for k in np.argsort(-bad, kind="stable")[: min(n_worst, n)]]
    even = [int(k) for k in np.linspace(0, n - 1, n_even).round()] if n_even else []
    chosen = list(dict.fromkeys(worst + even))
    fit = m.info.get("plane")
    coefs = None if fit is None else fit.coef
    radius = float(m.info["radius"])
    tiles: dict[tuple[str, int], NDArray[np.uint8]] = {}
    for side in ("left", "right"):
        tr = tracks[side]
        fidx = np.asarray(tr["frame_index"])
        want: dict[int, list[int]] = {}
        for k in chosen:
            want.setdefault(int(fidx[k]), []).append(k)
        last = max(want)
        for n_dec, (_, fr) in enumerate(iter_frames(tr["video"])):
            if n_dec in want:
                img = fr.to_ndarray(format="bgr24")
                for k in want[n_dec]:
                    flag = m.flags[k] or "ok"
                    label = (
                        f"{side} t={m.t[k]:.3f}s eta={m.eta[k] * 1e3:.2f}"
                        f"+-{m.eta_u[k] * 1e3:.2f}mm {flag}"
                    )
                    coef = None if coefs is None else coefs[k].copy()
                    if coef is not None and fit.levels is not None:
                        # this camera's own level (the edge offset it sees)
                        coef[0] = fit.levels[k, 0 if side == "left" else 1]
                    tiles[(side, k)] = _draw(img, tr, k, coef, m.peak[k], radius, label)
            if n_dec >= last:
                break
    frames = []
    for k in chosen:
        if ("left", k) in tiles and ("right", k) in tiles:
            p = out / f"frame_{k:05d}.png"
            cv2.imwrite(str(p), _hstack([tiles[("left", k)], tiles[("right", k)]]))
            frames.append(p)
    rows = [
        _hstack([tiles[("left", k)], tiles[("right", k)]])
        for k in worst
        if ("left", k) in tiles and ("right", k) in tiles
    ]
    ncol = 3
    wmax = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, wmax - r.shape[1]), (0, 0))) for r in rows]
    while len(rows) % ncol:
        rows.append(np.zeros_like(rows[0]))
    grid = np.concatenate(
        [np.concatenate(rows[i : i + ncol], axis=1) for i in range(0, len(rows), ncol)],
        axis=0,
    )
    sheet = out / "contact_sheet.png"
    cv2.imwrite(str(sheet), grid)
    return DebugFiles(frames, sheet, worst)
