"""The plane back-projection is exact for exact edge rays, whichever way the surface tilts.

Issue 15, Session 2b: the default method reads +9..+11 % when the surface's high point
faces the cameras and -5..-11 % when it faces away (slopes 0.2-0.3). This test shows
that the geometry (wall back-projection + plane fit) is not the cause: the topmost ray
through liquid of each column, found here by brute-force sampling of the ray against the
known plane and cylinder (no renderer, no segmentation), gives back the plane.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from sloshlab.vision.surface import fit_planes, peak_from_planes
from sloshlab.vision.synthetic import SyntheticRig, default_rig


def _first_liquid_rays(
    rig: SyntheticRig, marker2cam: NDArray[np.float64], a: float, b: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Camera centre and, per 16th column, the highest ray (0.02 px) that meets liquid."""
    R, h0 = rig.radius, rig.fill_height
    m2c = np.linalg.inv(rig.container2marker())
    cam2m = np.linalg.inv(marker2cam)
    o_c = m2c[:3, :3] @ cam2m[:3, 3] + m2c[:3, 3]
    rot = m2c[:3, :3] @ cam2m[:3, :3]
    W, H = rig.intrinsics.width, rig.intrinsics.height

    def first(
        u: int, rows: NDArray[np.float64], ns: int
    ) -> tuple[int, NDArray[np.float64]]:
        uv = np.stack([np.full(rows.size, float(u)), rows], axis=-1)
        d = rig.intrinsics.rays(uv) @ rot.T
        s = np.linspace(0.15, 0.45, ns)  # the container lies 0.21-0.31 m away
        p = o_c[None, None, :] + s[None, :, None] * d[:, None, :]
        liquid = (
            (p[..., 0] ** 2 + p[..., 1] ** 2 < R * R)
            & (p[..., 2] < h0 + a * p[..., 0] + b * p[..., 1])
            & (p[..., 2] > 0)
        ).any(axis=1)
        return (int(np.argmax(liquid)) if liquid.any() else -1), d

    dirs = []
    for u in range(8, W, 16):
        k, _ = first(u, np.arange(0.0, H, 1.0), 400)
        if k <= 0:
            dirs.append(np.full(3, np.nan))
            continue
        k2, d = first(u, np.arange(k - 1.5, k + 0.5, 0.02), 3000)
        dirs.append(d[k2] if k2 >= 0 else np.full(3, np.nan))
    return o_c, np.asarray(dirs)[None]


@pytest.mark.parametrize("azimuth_deg", [-90.0, 90.0])
def test_plane_back_projection_is_exact_for_either_tilt(azimuth_deg: float) -> None:
    rig = default_rig(640, 360)
    slope = 0.3  # 14.7 mm at the wall, the lab arc's peak
    a = slope * np.cos(np.radians(azimuth_deg))
    b = slope * np.sin(np.radians(azimuth_deg))
    poses = (rig.marker2cam_left, rig.marker2cam_right)
    cams = [_first_liquid_rays(rig, T, a, b) for T in poses]
    rest = [_first_liquid_rays(rig, T, 0.0, 0.0) for T in poses]
    init = (rig.fill_height, 0.0, 0.0)
    fit = fit_planes(cams, rig.radius, init=init)
    fit0 = fit_planes(rest, rig.radius, init=init)
    eta, _ = peak_from_planes(fit.coef, fit0.coef[0], rig.radius)
    # 0.02 px row steps at ~0.25 mm/px: far below the +-1.5 mm seen on rendered video
    assert float(eta[0]) == pytest.approx(slope * rig.radius, rel=0.005)
    assert fit.coef[0, 1:] == pytest.approx([a, b], abs=2e-3)
